//! The storage of a rosbag2 recording: a directory with `metadata.yaml`, a bare MCAP file or a
//! bare SQLite `.db3` file, read message by message in recording order per file.

use crate::error::BagError;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Longest MCAP record accepted: far above any message skillseg reads, and it keeps a corrupt
/// length from allocating the machine's memory.
const MAX_RECORD_BYTES: usize = 256 << 20;

/// Bytes read from an MCAP file at a time.
const READ_BYTES: usize = 1 << 16;

/// One recorded message, borrowed from the storage.
#[derive(Clone, Copy, Debug)]
pub struct RawMessage<'a> {
    /// Topic name.
    pub topic: &'a str,
    /// Message type, e.g. `geometry_msgs/msg/WrenchStamped`.
    pub type_name: &'a str,
    /// When the recorder received it, ns (the bag's clock, not the header stamp).
    pub log_time_ns: i64,
    /// The CDR bytes.
    pub data: &'a [u8],
}

/// What reading the storage found besides the messages.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StorageSummary {
    /// The storage files read, in order.
    pub files: Vec<PathBuf>,
    /// Every topic of the bag with its type, in order of first appearance.
    pub topics: Vec<(String, String)>,
    /// Problems that did not stop reading, e.g. a file cut off by a crash; each names its
    /// storage file only if the bag has several (the caller names the bag).
    pub warnings: Vec<String>,
}

impl StorageSummary {
    fn add_topic(&mut self, name: &str, type_name: &str) {
        if !self.topics.iter().any(|(known, _)| known == name) {
            self.topics.push((name.to_owned(), type_name.to_owned()));
        }
    }
}

/// Whether `path` looks like a rosbag2 recording: a `.mcap` or `.db3` file, or a directory with
/// a `metadata.yaml` or with such files in it.
pub fn is_bag(path: &Path) -> bool {
    if path.is_dir() {
        return path.join("metadata.yaml").is_file() || !storage_files_in(path).is_empty();
    }
    storage_kind(path).is_some()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum StorageKind {
    Mcap,
    Sqlite,
}

fn storage_kind(path: &Path) -> Option<StorageKind> {
    let extension = path.extension()?.to_str()?.to_ascii_lowercase();
    match extension.as_str() {
        "mcap" => Some(StorageKind::Mcap),
        "db3" => Some(StorageKind::Sqlite),
        _ => None,
    }
}

/// The `.mcap` and `.db3` files of a directory in the order rosbag2 splits them
/// (`NAME_0`, `NAME_1`, ..., compared by number).
fn storage_files_in(directory: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(directory) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|entry| entry.ok().map(|entry| entry.path()))
        .filter(|path| path.is_file() && storage_kind(path).is_some())
        .collect();
    let split_number = |path: &PathBuf| {
        let stem = path.file_stem()?.to_str()?;
        stem.rsplit_once('_')?.1.parse::<u64>().ok()
    };
    files.sort_by(|a, b| (split_number(a), a).cmp(&(split_number(b), b)));
    files
}

/// Reads every message of the topics `wanted` accepts, in file order, calling `on_message`
/// for each; an error from it stops the reading.
pub fn read_messages(
    path: &Path,
    wanted: &dyn Fn(&str) -> bool,
    on_message: &mut dyn FnMut(RawMessage<'_>) -> Result<(), BagError>,
) -> Result<StorageSummary, BagError> {
    let mut summary = StorageSummary::default();
    let files = if path.is_dir() {
        bag_directory_files(path, &mut summary)?
    } else if path.is_file() {
        vec![path.to_owned()]
    } else {
        return Err(BagError::file(path, "no such file or directory"));
    };
    for file in files {
        // Warnings are about the bag; they name a file only when the bag has several.
        let label = if file == path {
            String::new()
        } else {
            format!(
                "{}: ",
                file.file_name().unwrap_or_default().to_string_lossy()
            )
        };
        let before = summary.warnings.len();
        match storage_kind(&file) {
            Some(StorageKind::Mcap) => read_mcap(&file, wanted, on_message, &mut summary)?,
            Some(StorageKind::Sqlite) => read_sqlite(&file, wanted, on_message, &mut summary)?,
            None => {
                return Err(BagError::file(
                    &file,
                    "not a rosbag2 storage file (expected .mcap or .db3)",
                ));
            }
        }
        for warning in &mut summary.warnings[before..] {
            warning.insert_str(0, &label);
        }
        summary.files.push(file);
    }
    Ok(summary)
}

/// The storage files of a bag directory: those `metadata.yaml` lists, or without it (a
/// recording that never closed) the `.mcap` and `.db3` files present, with a warning.
fn bag_directory_files(
    directory: &Path,
    summary: &mut StorageSummary,
) -> Result<Vec<PathBuf>, BagError> {
    let metadata = directory.join("metadata.yaml");
    if !metadata.is_file() {
        let files = storage_files_in(directory);
        if files.is_empty() {
            return Err(BagError::file(
                directory,
                "not a rosbag2 bag: no metadata.yaml and no .mcap or .db3 file in the directory",
            ));
        }
        summary.warnings.push(format!(
            "no metadata.yaml (the recording did not close?); reading {}",
            files
                .iter()
                .filter_map(|file| file.file_name().map(|name| name.to_string_lossy()))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        return Ok(files);
    }
    let text = std::fs::read_to_string(&metadata)
        .map_err(|err| BagError::file(&metadata, format!("cannot read: {err}")))?;
    parse_metadata(&text)
        .map(|names| names.iter().map(|name| directory.join(name)).collect())
        .map_err(|problem| BagError::file(&metadata, problem))
}

/// The storage file names `metadata.yaml` lists, after checking that skillseg can read them.
fn parse_metadata(text: &str) -> Result<Vec<String>, String> {
    use yaml_rust2::{Yaml, YamlLoader};
    let documents = YamlLoader::load_from_str(text).map_err(|err| format!("not YAML: {err}"))?;
    let info = documents
        .first()
        .map(|document| &document["rosbag2_bagfile_information"])
        .filter(|info| !info.is_badvalue())
        .ok_or("no `rosbag2_bagfile_information`: not a rosbag2 metadata file")?;
    if let Some(format) = info["compression_format"].as_str()
        && !format.is_empty()
    {
        return Err(format!(
            "the bag is compressed as a whole ({format}, mode {}); decompress it first with \
             `ros2 bag decompress` (MCAP chunk compression needs no such step)",
            info["compression_mode"].as_str().unwrap_or("?")
        ));
    }
    if let Some(storage) = info["storage_identifier"].as_str()
        && !matches!(storage, "mcap" | "sqlite3")
    {
        return Err(format!(
            "storage `{storage}` is not supported (expected mcap or sqlite3)"
        ));
    }
    let files: Vec<String> = match &info["relative_file_paths"] {
        Yaml::Array(items) => items
            .iter()
            .map(|item| {
                item.as_str()
                    .map(str::to_owned)
                    .ok_or("relative_file_paths holds a non-string entry")
            })
            .collect::<Result<_, _>>()?,
        _ => return Err("no `relative_file_paths` list".into()),
    };
    if files.is_empty() {
        return Err("relative_file_paths is empty: the bag has no storage file".into());
    }
    if let Some(bad) = files
        .iter()
        .find(|name| Path::new(name).is_absolute() || name.contains(".."))
    {
        return Err(format!(
            "file `{bad}` is not a plain path inside the bag directory"
        ));
    }
    Ok(files)
}

/// Streams an MCAP file. A file cut off by a crash (no footer, possibly inside a chunk) is read
/// up to its last complete message, with a warning naming where it stopped.
fn read_mcap(
    path: &Path,
    wanted: &dyn Fn(&str) -> bool,
    on_message: &mut dyn FnMut(RawMessage<'_>) -> Result<(), BagError>,
    summary: &mut StorageSummary,
) -> Result<(), BagError> {
    let mut file =
        File::open(path).map_err(|err| BagError::file(path, format!("cannot open: {err}")))?;
    let options = LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_record_length_limit(MAX_RECORD_BYTES);
    let mut reader = LinearReader::new_with_options(options);
    let mut schemas: HashMap<u16, String> = HashMap::new();
    // Channel id -> (topic, type, whether it is wanted).
    let mut channels: HashMap<u16, (String, String, bool)> = HashMap::new();
    let mut bytes_read: u64 = 0;
    let mut messages: u64 = 0;
    let mut last: Option<(String, i64)> = None;
    let mut data_ended = false;
    while let Some(event) = reader.next_event() {
        let (opcode, data) = match event {
            Ok(LinearReadEvent::ReadRequest(wanted_bytes)) => {
                let buffer = reader.insert(wanted_bytes.max(READ_BYTES));
                let read = file
                    .read(buffer)
                    .map_err(|err| BagError::file(path, format!("cannot read: {err}")))?;
                reader.notify_read(read);
                bytes_read += read as u64;
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
            Err(mcap::McapError::UnexpectedEof) => {
                summary.warnings.push(truncation_warning(
                    bytes_read,
                    messages,
                    last.as_ref(),
                    data_ended,
                ));
                return Ok(());
            }
            Err(err) => {
                return Err(BagError::file(
                    path,
                    format!(
                        "corrupt MCAP after {messages} message(s), near byte {bytes_read}: {err}"
                    ),
                ));
            }
        };
        let record = mcap::parse_record(opcode, data).map_err(|err| {
            BagError::file(
                path,
                format!("corrupt MCAP record (opcode {opcode:#04x}) near byte {bytes_read}: {err}"),
            )
        })?;
        match record {
            mcap::records::Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            mcap::records::Record::Channel(channel) => {
                let type_name = schemas.get(&channel.schema_id).cloned().unwrap_or_default();
                if channel.message_encoding != "cdr" && wanted(&channel.topic) {
                    return Err(BagError::topic(
                        path,
                        &channel.topic,
                        format!(
                            "message encoding `{}` is not supported (expected cdr)",
                            channel.message_encoding
                        ),
                    ));
                }
                summary.add_topic(&channel.topic, &type_name);
                let is_wanted = wanted(&channel.topic);
                channels.insert(channel.id, (channel.topic, type_name, is_wanted));
            }
            mcap::records::Record::Message { header, data } => {
                let Some((topic, type_name, is_wanted)) = channels.get(&header.channel_id) else {
                    return Err(BagError::file(
                        path,
                        format!(
                            "a message near byte {bytes_read} names channel {}, which no channel \
                             record defined before it",
                            header.channel_id
                        ),
                    ));
                };
                messages += 1;
                let log_time_ns = i64::try_from(header.log_time).unwrap_or(i64::MAX);
                if *is_wanted {
                    on_message(RawMessage {
                        topic,
                        type_name,
                        log_time_ns,
                        data: &data,
                    })?;
                }
                match &mut last {
                    Some((last_topic, time)) => {
                        if last_topic != topic {
                            topic.clone_into(last_topic);
                        }
                        *time = log_time_ns;
                    }
                    None => last = Some((topic.clone(), log_time_ns)),
                }
            }
            mcap::records::Record::DataEnd(_) => data_ended = true,
            _ => {}
        }
    }
    Ok(())
}

fn truncation_warning(
    bytes_read: u64,
    messages: u64,
    last: Option<&(String, i64)>,
    data_ended: bool,
) -> String {
    if data_ended {
        return format!(
            "the file is cut off in its summary after all {messages} message(s) (byte \
             {bytes_read}); nothing was lost"
        );
    }
    let last = match last {
        Some((topic, time)) => format!(
            ", the last one on {topic} received at {:.6} s (bag clock)",
            *time as f64 * 1e-9
        ),
        None => String::new(),
    };
    format!(
        "the recording is cut off (no footer, a crash?) at byte {bytes_read}; read the \
         {messages} complete message(s) before it{last}"
    )
}

/// Reads a rosbag2 SQLite file: the `topics` and `messages` tables, in timestamp order. A
/// database that breaks off part way (a damaged last page) is read up to the last row it gave,
/// with a warning.
fn read_sqlite(
    path: &Path,
    wanted: &dyn Fn(&str) -> bool,
    on_message: &mut dyn FnMut(RawMessage<'_>) -> Result<(), BagError>,
    summary: &mut StorageSummary,
) -> Result<(), BagError> {
    use rusqlite::{Connection, OpenFlags};
    let sql_error = |err: rusqlite::Error| BagError::file(path, format!("SQLite: {err}"));
    let connection = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(sql_error)?;
    let mut topics: HashMap<i64, (String, String)> = HashMap::new();
    {
        let mut statement = connection
            .prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id")
            .map_err(|err| {
                BagError::file(
                    path,
                    format!("not a rosbag2 SQLite bag (table topics): {err}"),
                )
            })?;
        let mut rows = statement.query([]).map_err(sql_error)?;
        while let Some(row) = rows.next().map_err(sql_error)? {
            let id: i64 = row.get(0).map_err(sql_error)?;
            let name: String = row.get(1).map_err(sql_error)?;
            let type_name: String = row.get(2).map_err(sql_error)?;
            let format: String = row.get(3).map_err(sql_error)?;
            if format != "cdr" && wanted(&name) {
                return Err(BagError::topic(
                    path,
                    &name,
                    format!("serialization format `{format}` is not supported (expected cdr)"),
                ));
            }
            summary.add_topic(&name, &type_name);
            if wanted(&name) {
                topics.insert(id, (name, type_name));
            }
        }
    }
    let mut statement = connection
        .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
        .map_err(|err| {
            BagError::file(
                path,
                format!("not a rosbag2 SQLite bag (table messages): {err}"),
            )
        })?;
    let mut rows = statement.query([]).map_err(sql_error)?;
    let mut count: u64 = 0;
    loop {
        let row = match rows.next() {
            Ok(Some(row)) => row,
            Ok(None) => return Ok(()),
            Err(err) if count > 0 => {
                summary.warnings.push(format!(
                    "stopped after {count} message(s), the database breaks off: {err}"
                ));
                return Ok(());
            }
            Err(err) => return Err(sql_error(err)),
        };
        count += 1;
        let topic_id: i64 = row.get(0).map_err(sql_error)?;
        let Some((topic, type_name)) = topics.get(&topic_id) else {
            continue;
        };
        let log_time_ns: i64 = row.get(1).map_err(sql_error)?;
        let data = row.get_ref(2).map_err(sql_error)?;
        let data = data
            .as_blob()
            .map_err(|_| BagError::topic(path, topic, "a message's data is not a blob"))?;
        on_message(RawMessage {
            topic,
            type_name,
            log_time_ns,
            data,
        })?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metadata_lists_the_files_and_rejects_what_cannot_be_read() {
        let good = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  \
                    relative_file_paths:\n    - demo_0.db3\n    - demo_1.db3\n  \
                    compression_format: \"\"\n  compression_mode: \"\"\n";
        assert_eq!(parse_metadata(good).unwrap(), ["demo_0.db3", "demo_1.db3"]);
        let compressed = good.replace("compression_format: \"\"", "compression_format: zstd");
        assert!(
            parse_metadata(&compressed)
                .unwrap_err()
                .contains("decompress")
        );
        let escaping = good.replace("demo_1.db3", "../../etc/passwd");
        assert!(parse_metadata(&escaping).is_err());
        assert!(parse_metadata("a: 1").is_err());
        assert!(parse_metadata(": : :\n\t-").is_err());
    }

    #[test]
    fn split_files_sort_by_number() {
        let directory = tempfile::tempdir().unwrap();
        for name in ["bag_10.mcap", "bag_2.mcap", "bag_0.mcap", "notes.txt"] {
            std::fs::write(directory.path().join(name), b"").unwrap();
        }
        let names: Vec<String> = storage_files_in(directory.path())
            .iter()
            .map(|path| path.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["bag_0.mcap", "bag_2.mcap", "bag_10.mcap"]);
        assert!(is_bag(directory.path()));
    }
}
