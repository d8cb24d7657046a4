//! Writing demonstration CSV v1.

use crate::atomic::write_atomic;
use crate::error::FileError;
use crate::format::{HEADER, LABEL_COLUMN, Shortest};
use crate::is_gzip;
use flate2::Compression;
use flate2::write::GzEncoder;
use skillseg_core::{Demonstration, Sample, Skill};
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Writes demonstration CSV v1 one sample at a time, for producers that never hold a whole
/// recording (simulators, live capture).
pub struct DemoWriter<W: Write> {
    output: W,
    labelled: bool,
}

impl<W: Write> DemoWriter<W> {
    /// Writes the header, with the `label` column iff `labelled`.
    pub fn new(mut output: W, labelled: bool) -> io::Result<Self> {
        output.write_all(HEADER.as_bytes())?;
        if labelled {
            write!(output, ",{LABEL_COLUMN}")?;
        }
        output.write_all(b"\n")?;
        Ok(DemoWriter { output, labelled })
    }

    /// Writes one sample line. `label` must be given iff the writer is labelled.
    pub fn push(&mut self, sample: &Sample, label: Option<Skill>) -> io::Result<()> {
        if self.labelled != label.is_some() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                if self.labelled {
                    "a labelled CSV needs a label for every sample"
                } else {
                    "an unlabelled CSV cannot take a label"
                },
            ));
        }
        let q = &sample.orientation;
        let values = [
            sample.time,
            sample.position.x,
            sample.position.y,
            sample.position.z,
            q.w,
            q.i,
            q.j,
            q.k,
            sample.force.x,
            sample.force.y,
            sample.force.z,
            sample.torque.x,
            sample.torque.y,
            sample.torque.z,
            sample.gripper_width,
        ];
        for value in values {
            write!(self.output, "{},", Shortest(value))?;
        }
        write!(self.output, "{}", sample.gripper_state.code())?;
        if let Some(label) = label {
            write!(self.output, ",{}", label.name())?;
        }
        self.output.write_all(b"\n")
    }

    /// Flushes and returns the underlying writer.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.output.flush()?;
        Ok(self.output)
    }
}

/// Writes a demonstration as CSV v1 to any writer, with a label column iff it is labelled.
pub fn write_csv<W: Write>(output: W, demo: &Demonstration) -> io::Result<W> {
    let labels = demo.labels();
    let mut writer = DemoWriter::new(output, labels.is_some())?;
    for (index, sample) in demo.samples().iter().enumerate() {
        writer.push(sample, labels.map(|labels| labels[index]))?;
    }
    writer.into_inner()
}

/// Writes a demonstration file atomically, gzip-compressed if the name ends in `.gz`.
///
/// A crash at any moment leaves either the previous file or the complete new one.
pub fn write_demonstration(path: impl AsRef<Path>, demo: &Demonstration) -> Result<(), FileError> {
    let path = path.as_ref();
    write_atomic(path, |output| {
        if is_gzip(path) {
            // Buffer before the encoder: compressing each small `write!` on its own is slow.
            let encoder = GzEncoder::new(output, Compression::default());
            let buffered = write_csv(BufWriter::with_capacity(1 << 16, encoder), demo)?;
            buffered
                .into_inner()
                .map_err(|err| err.into_error())?
                .finish()?;
        } else {
            write_csv(output, demo)?;
        }
        Ok(())
    })
}
