//! The error of reading a bag.

use std::fmt;
use std::path::PathBuf;

/// Why a bag could not be read: the file, and where it applies the topic and the message
/// (1-based, counted per topic in recording order), with the problem.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagError {
    /// The bag, or the file of the bag, that has the problem.
    pub path: PathBuf,
    /// The topic, if the problem is in one.
    pub topic: Option<String>,
    /// The message of that topic, 1-based.
    pub message: Option<u64>,
    /// What is wrong.
    pub problem: String,
}

impl BagError {
    /// A problem of the file as a whole.
    pub fn file(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        BagError {
            path: path.into(),
            topic: None,
            message: None,
            problem: problem.into(),
        }
    }

    /// A problem of a topic as a whole.
    pub fn topic(path: impl Into<PathBuf>, topic: &str, problem: impl Into<String>) -> Self {
        BagError {
            topic: Some(topic.to_owned()),
            ..BagError::file(path, problem)
        }
    }

    /// A problem of one message.
    pub fn message(
        path: impl Into<PathBuf>,
        topic: &str,
        message: u64,
        problem: impl Into<String>,
    ) -> Self {
        BagError {
            message: Some(message),
            ..BagError::topic(path, topic, problem)
        }
    }
}

impl fmt::Display for BagError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.path.display())?;
        if let Some(topic) = &self.topic {
            write!(f, "topic {topic}")?;
            if let Some(message) = self.message {
                write!(f, ", message {message}")?;
            }
            write!(f, ": ")?;
        }
        write!(f, "{}", self.problem)
    }
}

impl std::error::Error for BagError {}
