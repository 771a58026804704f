//! MCAP recordings: the one writer every stage that records uses (the teach recorder now, the executor and
//! `reach record` later), and a reader for importing recordings.
//!
//! Every channel carries a schema, so Foxglove, the Python `mcap` package and `mcap-ros2-support` decode
//! the file with no code of ours:
//! - CDR channels ([`McapWriter::add_cdr_channel`]): schema name [`CdrMessage::TYPE_NAME`], schema
//!   encoding `ros2msg`, schema data [`CdrMessage::SCHEMA`], message encoding `cdr`, payloads exactly as
//!   they travel on zenoh ([`crate::codec`]);
//! - JSON channels ([`McapWriter::add_json_channel`]): schema encoding `jsonschema`, message encoding
//!   `json`.
//!
//! Times are nanoseconds (`log_time`, `publish_time`), as MCAP wants. Chunks are lz4-compressed (every
//! MCAP reader supports lz4; the 1 kHz streams of a `reach paper` run shrink from 164 MB to 81 MB). The
//! reader reads uncompressed and lz4 chunks and refuses zstd ones (the workspace builds `mcap` without zstd)
//! with a message that says how to convert them.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::codec::{decode_cdr, encode_cdr, encode_json, CdrMessage, CdrWriter};

/// Schema encoding of CDR channels (ROS 2 `.msg` text).
pub const ROS2MSG: &str = "ros2msg";
/// Message encoding of CDR channels.
pub const CDR: &str = "cdr";
/// Schema encoding of JSON channels.
pub const JSONSCHEMA: &str = "jsonschema";
/// Message encoding of JSON channels.
pub const JSON: &str = "json";
/// The MCAP profile reach writes (CDR channels follow the ROS 2 conventions).
pub const PROFILE: &str = "ros2";

/// What went wrong writing or reading a recording. It names the file and what would be right.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("cannot {action} {path}: {reason}")]
    Io { action: &'static str, path: PathBuf, reason: String },
    #[error("{path} is not a readable MCAP file: {reason}")]
    Format { path: PathBuf, reason: String },
    #[error("{path}: no channel with topic {topic:?} (channels: {available})")]
    NoSuchChannel { path: PathBuf, topic: String, available: String },
    #[error("{path}: message {index} on {topic:?} does not decode as {type_name}: {reason}")]
    Decode { path: PathBuf, topic: String, index: usize, type_name: &'static str, reason: String },
    #[error("recording {path}: {reason}")]
    Write { path: PathBuf, reason: String },
}

/// A channel of an open [`McapWriter`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChannelId(u16);

/// What [`McapWriter::finish`] wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RecordingSummary {
    pub path: PathBuf,
    pub messages: u64,
    pub channels: usize,
    pub metadata_records: usize,
}

/// Writes one MCAP file.
pub struct McapWriter<W: Write + Seek = BufWriter<File>> {
    writer: mcap::Writer<W>,
    path: PathBuf,
    sequences: HashMap<u16, u32>,
    cdr: CdrWriter,
    messages: u64,
    metadata_records: usize,
}

impl McapWriter<BufWriter<File>> {
    /// Create (or truncate) `path`, creating its parent directories.
    pub fn create(path: &Path) -> Result<Self, RecordingError> {
        let io = |action, e: std::io::Error| RecordingError::Io {
            action,
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| io("create the directory of", e))?;
        }
        let file = File::create(path).map_err(|e| io("create", e))?;
        Self::new(BufWriter::new(file), path)
    }
}

impl<W: Write + Seek> McapWriter<W> {
    /// Write MCAP into `sink`; `path` only names it in errors and the summary.
    pub fn new(sink: W, path: &Path) -> Result<Self, RecordingError> {
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .profile(PROFILE)
            .library(concat!("reach-protocol/", env!("CARGO_PKG_VERSION")));
        let writer = options.create(sink).map_err(|e| RecordingError::Write {
            path: path.to_path_buf(),
            reason: format!("cannot start the file: {e}"),
        })?;
        Ok(Self {
            writer,
            path: path.to_path_buf(),
            sequences: HashMap::new(),
            cdr: CdrWriter::new(),
            messages: 0,
            metadata_records: 0,
        })
    }

    fn err(&self, what: &str, e: mcap::McapError) -> RecordingError {
        RecordingError::Write { path: self.path.clone(), reason: format!("{what}: {e}") }
    }

    fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema: &[u8],
        message_encoding: &str,
    ) -> Result<ChannelId, RecordingError> {
        let schema_id = self
            .writer
            .add_schema(schema_name, schema_encoding, schema)
            .map_err(|e| self.err(&format!("add schema {schema_name}"), e))?;
        let id = self
            .writer
            .add_channel(schema_id, topic, message_encoding, &BTreeMap::new())
            .map_err(|e| self.err(&format!("add channel {topic}"), e))?;
        Ok(ChannelId(id))
    }

    /// A channel of CDR messages of type `M` (schema `M::TYPE_NAME`, `ros2msg`, message encoding `cdr`).
    pub fn add_cdr_channel<M: CdrMessage>(&mut self, topic: &str) -> Result<ChannelId, RecordingError> {
        self.add_channel(topic, M::TYPE_NAME, ROS2MSG, M::SCHEMA.as_bytes(), CDR)
    }

    /// A channel of JSON messages described by `json_schema` (a JSON Schema document) named `schema_name`.
    pub fn add_json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        json_schema: &serde_json::Value,
    ) -> Result<ChannelId, RecordingError> {
        let schema = serde_json::to_vec(json_schema).expect("JSON values serialise");
        self.add_channel(topic, schema_name, JSONSCHEMA, &schema, JSON)
    }

    /// Write an already-encoded payload on `channel`; times in ns.
    pub fn write_raw(
        &mut self,
        channel: ChannelId,
        data: &[u8],
        log_time_ns: u64,
        publish_time_ns: u64,
    ) -> Result<(), RecordingError> {
        let seq = self.sequences.entry(channel.0).or_insert(0);
        *seq = seq.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: channel.0,
            sequence: *seq,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        self.writer.write_to_known_channel(&header, data).map_err(|e| RecordingError::Write {
            path: self.path.clone(),
            reason: format!("write message: {e}"),
        })?;
        self.messages += 1;
        Ok(())
    }

    /// Encode `msg` as CDR and write it on `channel`.
    pub fn write_cdr<M: CdrMessage>(
        &mut self,
        channel: ChannelId,
        msg: &M,
        log_time_ns: u64,
        publish_time_ns: u64,
    ) -> Result<(), RecordingError> {
        let mut cdr = std::mem::take(&mut self.cdr);
        let r = self.write_raw(channel, encode_cdr(msg, &mut cdr), log_time_ns, publish_time_ns);
        self.cdr = cdr;
        r
    }

    /// Write `value` as JSON on `channel`.
    pub fn write_json<T: Serialize>(
        &mut self,
        channel: ChannelId,
        value: &T,
        log_time_ns: u64,
        publish_time_ns: u64,
    ) -> Result<(), RecordingError> {
        self.write_raw(channel, &encode_json(value), log_time_ns, publish_time_ns)
    }

    /// A metadata record: `name` and string key/values.
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), RecordingError> {
        let m = mcap::records::Metadata { name: name.into(), metadata: entries };
        self.writer.write_metadata(&m).map_err(|e| self.err(&format!("write metadata {name}"), e))?;
        self.metadata_records += 1;
        Ok(())
    }

    /// Write the summary and footer and flush; the file is complete only after this.
    pub fn finish(mut self) -> Result<RecordingSummary, RecordingError> {
        let summary = self.writer.finish().map_err(|e| self.err("finish", e))?;
        let mut sink = self.writer.into_inner();
        sink.flush().map_err(|e| RecordingError::Io {
            action: "flush",
            path: self.path.clone(),
            reason: e.to_string(),
        })?;
        Ok(RecordingSummary {
            path: self.path,
            messages: self.messages,
            channels: summary.channels.len(),
            metadata_records: self.metadata_records,
        })
    }
}

/// A channel of a recording as the reader sees it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ChannelInfo {
    pub topic: String,
    pub message_encoding: String,
    /// Schema name and encoding; `None` for a channel without a schema.
    pub schema_name: Option<String>,
    pub schema_encoding: Option<String>,
    pub messages: usize,
}

/// One message of a recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecordedMessage {
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    pub data: Vec<u8>,
}

/// A metadata record: its name and string key/values.
pub type MetadataRecord = (String, BTreeMap<String, String>);

/// An MCAP file read into memory, for import and tests (recordings of demonstrations are megabytes).
pub struct McapFile {
    path: PathBuf,
    bytes: Vec<u8>,
}

/// The largest record or (decompressed) chunk a recording may hold: 256 MiB, far above the chunks writers
/// make (reach's and the mcap CLI's are ~1 MiB) and an allocation any host running reach can make.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

impl McapFile {
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let bytes = std::fs::read(path).map_err(|e| RecordingError::Io {
            action: "read",
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::from_bytes(bytes, path)
    }

    /// Check the magic and every record's length (see `check_record_lengths`) and keep `bytes`; `path`
    /// names the file in errors.
    pub fn from_bytes(bytes: Vec<u8>, path: &Path) -> Result<Self, RecordingError> {
        if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
            return Err(RecordingError::Format {
                path: path.to_path_buf(),
                reason: format!(
                    "it does not start with the MCAP magic bytes 89 4D 43 41 50 30 0D 0A ({} bytes long)",
                    bytes.len()
                ),
            });
        }
        let file = Self { path: path.to_path_buf(), bytes };
        file.check_record_lengths()?;
        Ok(file)
    }

    fn format(&self, e: impl std::fmt::Display) -> RecordingError {
        let s = e.to_string();
        let reason = if s.contains("ompression") || s.contains("zstd") || s.contains("lz4") {
            format!(
                "{s} (reach reads uncompressed and lz4 MCAP: convert with `mcap compress --compression lz4`)"
            )
        } else {
            s
        };
        RecordingError::Format { path: self.path.clone(), reason }
    }

    fn stream(&self) -> Result<mcap::MessageStream<'_>, RecordingError> {
        mcap::MessageStream::new(&self.bytes).map_err(|e| self.format(e))
    }

    /// Every record, inside chunks too, read once with lengths capped at [`MAX_RECORD_BYTES`] and chunk CRCs
    /// checked before their records are used. `mcap::MessageStream` caps nothing: a corrupt length inside a
    /// chunk (one flipped byte of compressed data) made it reserve exabytes and abort the process. What
    /// passes here, the stream then reads with allocations within that cap.
    ///
    /// A first pass takes each chunk whole and checks the framing of the records inside an uncompressed
    /// one ([`check_chunk_framing`]) before the second descends into it (the records outside chunks are
    /// checked in both, so that a file cut short after a bad one names it).
    fn check_record_lengths(&self) -> Result<(), RecordingError> {
        use mcap::records::op;
        for whole_chunks in [true, false] {
            self.each_record(whole_chunks, |opcode, data| {
                if opcode == op::CHUNK {
                    return check_chunk_framing(data)
                        .map_err(|what| self.format(format!("a chunk of {} bytes: {what}", data.len())));
                }
                check_field_lengths(opcode, data).map_err(|field| {
                    self.format(format!(
                        "record opcode {opcode:#04x} of {} bytes: its {field} is longer than the record",
                        data.len()
                    ))
                })
            })?;
        }
        Ok(())
    }

    /// Every record of the file in order, lengths capped at [`MAX_RECORD_BYTES`], chunk CRCs checked before
    /// their records are used; a chunk as one record (`whole_chunks`) or as the records inside it.
    fn each_record(
        &self,
        whole_chunks: bool,
        mut f: impl FnMut(u8, &[u8]) -> Result<(), RecordingError>,
    ) -> Result<(), RecordingError> {
        use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
        let options = LinearReaderOptions::default()
            .with_record_length_limit(MAX_RECORD_BYTES)
            .with_prevalidate_chunk_crcs(true)
            .with_emit_chunks(whole_chunks);
        let mut reader = LinearReader::new_with_options(options);
        let mut at = 0;
        while let Some(event) = reader.next_event() {
            match event.map_err(|e| self.format(e))? {
                LinearReadEvent::ReadRequest(need) => {
                    let n = need.min(self.bytes.len() - at);
                    reader.insert(n).copy_from_slice(&self.bytes[at..at + n]);
                    reader.notify_read(n);
                    at += n;
                }
                LinearReadEvent::Record { opcode, data } => f(opcode, data)?,
            }
        }
        Ok(())
    }

    /// Every channel with its schema and message count, in topic order.
    pub fn channels(&self) -> Result<Vec<ChannelInfo>, RecordingError> {
        let mut by_topic: BTreeMap<String, ChannelInfo> = BTreeMap::new();
        for m in self.stream()? {
            let m = m.map_err(|e| self.format(e))?;
            let c = &m.channel;
            by_topic
                .entry(c.topic.clone())
                .or_insert_with(|| ChannelInfo {
                    topic: c.topic.clone(),
                    message_encoding: c.message_encoding.clone(),
                    schema_name: c.schema.as_ref().map(|s| s.name.clone()),
                    schema_encoding: c.schema.as_ref().map(|s| s.encoding.clone()),
                    messages: 0,
                })
                .messages += 1;
        }
        Ok(by_topic.into_values().collect())
    }

    /// The messages on `topic`, in file order.
    pub fn messages(&self, topic: &str) -> Result<Vec<RecordedMessage>, RecordingError> {
        let mut out = Vec::new();
        let mut topics = std::collections::BTreeSet::new();
        for m in self.stream()? {
            let m = m.map_err(|e| self.format(e))?;
            if m.channel.topic == topic {
                out.push(RecordedMessage {
                    log_time_ns: m.log_time,
                    publish_time_ns: m.publish_time,
                    data: m.data.into_owned(),
                });
            } else {
                topics.insert(m.channel.topic.clone());
            }
        }
        if out.is_empty() && !topics.is_empty() {
            return Err(RecordingError::NoSuchChannel {
                path: self.path.clone(),
                topic: topic.into(),
                available: topics.into_iter().collect::<Vec<_>>().join(", "),
            });
        }
        Ok(out)
    }

    /// The messages on `topic` decoded as CDR `M`, with their log times [ns].
    pub fn cdr_messages<M: CdrMessage>(&self, topic: &str) -> Result<Vec<(u64, M)>, RecordingError> {
        self.messages(topic)?
            .into_iter()
            .enumerate()
            .map(|(index, m)| {
                decode_cdr::<M>(&m.data).map(|msg| (m.log_time_ns, msg)).map_err(|e| RecordingError::Decode {
                    path: self.path.clone(),
                    topic: topic.into(),
                    index,
                    type_name: M::TYPE_NAME,
                    reason: e.to_string(),
                })
            })
            .collect()
    }

    /// Every metadata record (name, entries), in file order.
    pub fn metadata(&self) -> Result<Vec<MetadataRecord>, RecordingError> {
        let mut out = Vec::new();
        let reader = mcap::read::LinearReader::new(&self.bytes).map_err(|e| self.format(e))?;
        for r in reader {
            if let mcap::records::Record::Metadata(m) = r.map_err(|e| self.format(e))? {
                out.push((m.name, m.metadata));
            }
        }
        Ok(out)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
    pub fn bytes(&self) -> Cow<'_, [u8]> {
        Cow::Borrowed(&self.bytes)
    }
}

/// The records inside an uncompressed chunk (`chunk`: the chunk record's body) each have their opcode, their
/// length and all their bytes within the chunk's records. The mcap crate's reader subtracts each record's
/// length from what remains of its chunk unchecked: a record longer than the rest of its chunk wrapped that
/// count (the file after the chunk then read as its records) or, with overflow checks, panicked. Records in
/// a compressed chunk are framed in its decompressed bytes, which the reader bounds. `Err` says what
/// overran.
fn check_chunk_framing(chunk: &[u8]) -> Result<(), String> {
    // start and end time, uncompressed size and CRC: 8 + 8 + 8 + 4 bytes, then the compression string.
    let too_short = || format!("its header is cut short ({} bytes)", chunk.len());
    let len = |b: &[u8]| u64::from_le_bytes(b.try_into().expect("8 bytes"));
    let compression_len = chunk.get(28..32).ok_or_else(too_short)?;
    let compression_len = u32::from_le_bytes(compression_len.try_into().expect("4 bytes")) as usize;
    let after_compression = 32usize.checked_add(compression_len).ok_or_else(too_short)?;
    if compression_len > 0 {
        return Ok(());
    }
    let records_len = len(chunk.get(after_compression..after_compression + 8).ok_or_else(too_short)?);
    let rest = &chunk[after_compression + 8..];
    let mut records = rest
        .get(..usize::try_from(records_len).unwrap_or(usize::MAX))
        .ok_or_else(|| format!("its records claim {records_len} bytes, {} follow its header", rest.len()))?;
    while !records.is_empty() {
        let Some((head, body)) = records.split_at_checked(9) else {
            return Err(format!(
                "{} bytes at the end of its records, short of a record's opcode and length",
                records.len()
            ));
        };
        let record_len = len(&head[1..]);
        if record_len > body.len() as u64 {
            return Err(format!(
                "a record (opcode {:#04x}) in it claims {record_len} bytes, {} remain in the chunk",
                head[0],
                body.len()
            ));
        }
        records = &body[record_len as usize..];
    }
    Ok(())
}

/// Every length prefix inside an MCAP record (strings, maps, arrays, byte fields: the layouts of the MCAP
/// specification) fits in the record. The mcap crate's parser allocates by such a prefix before it reads
/// the bytes: a corrupt string length inside a 30-byte schema record asked for 4 GB. Chunks are checked by
/// their reader, which reports every record inside them here too. `Err` names the field.
fn check_field_lengths(opcode: u8, data: &[u8]) -> Result<(), &'static str> {
    use mcap::records::op;
    struct Fields<'a>(&'a [u8]);
    impl<'a> Fields<'a> {
        fn take(&mut self, n: u64, field: &'static str) -> Result<&'a [u8], &'static str> {
            if n > self.0.len() as u64 {
                return Err(field);
            }
            let (head, rest) = self.0.split_at(n as usize);
            self.0 = rest;
            Ok(head)
        }
        fn fixed(&mut self, n: u64, field: &'static str) -> Result<(), &'static str> {
            self.take(n, field).map(|_| ())
        }
        fn len32(&mut self, field: &'static str) -> Result<u64, &'static str> {
            let b = self.take(4, field)?;
            Ok(u64::from(u32::from_le_bytes(b.try_into().expect("4 bytes"))))
        }
        /// A string or a byte array with a u32 length.
        fn bytes32(&mut self, field: &'static str) -> Result<(), &'static str> {
            let n = self.len32(field)?;
            self.fixed(n, field)
        }
        fn bytes64(&mut self, field: &'static str) -> Result<(), &'static str> {
            let b = self.take(8, field)?;
            self.fixed(u64::from_le_bytes(b.try_into().expect("8 bytes")), field)
        }
        /// `Map<string, string>`: a u32 byte length, then pairs of strings, each within it.
        fn string_map(&mut self, field: &'static str) -> Result<(), &'static str> {
            let n = self.len32(field)?;
            let mut map = Fields(self.take(n, field)?);
            while !map.0.is_empty() {
                map.bytes32(field)?;
                map.bytes32(field)?;
            }
            Ok(())
        }
    }
    let mut f = Fields(data);
    match opcode {
        op::HEADER => {
            f.bytes32("profile")?;
            f.bytes32("library")
        }
        op::SCHEMA => {
            f.fixed(2, "id")?;
            f.bytes32("name")?;
            f.bytes32("encoding")?;
            f.bytes32("data")
        }
        op::CHANNEL => {
            f.fixed(4, "ids")?;
            f.bytes32("topic")?;
            f.bytes32("message encoding")?;
            f.string_map("metadata")
        }
        op::MESSAGE_INDEX => {
            f.fixed(2, "channel id")?;
            f.bytes32("records")
        }
        op::CHUNK_INDEX => {
            f.fixed(32, "chunk times and offsets")?;
            f.bytes32("message index offsets")?;
            f.fixed(8, "message index length")?;
            f.bytes32("compression")
        }
        op::ATTACHMENT => {
            f.fixed(16, "times")?;
            f.bytes32("name")?;
            f.bytes32("media type")?;
            f.bytes64("data")
        }
        op::ATTACHMENT_INDEX => {
            f.fixed(40, "offsets and times")?;
            f.bytes32("name")?;
            f.bytes32("media type")
        }
        op::STATISTICS => {
            f.fixed(42, "counts and times")?;
            f.bytes32("channel message counts")
        }
        op::METADATA => {
            f.bytes32("name")?;
            f.string_map("metadata")
        }
        op::METADATA_INDEX => {
            f.fixed(16, "offset and length")?;
            f.bytes32("name")
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by fuzzing `McapFile::from_bytes`: a schema record whose name claims 4 GB made the mcap crate
    /// allocate 4 GB before reading a byte of it; a prefix longer than its record is now a format error.
    #[test]
    fn a_length_prefix_longer_than_its_record_is_an_error() {
        let mut bytes = mcap::MAGIC.to_vec();
        let mut record = |op: u8, data: &[u8]| {
            bytes.push(op);
            bytes.extend_from_slice(&(data.len() as u64).to_le_bytes());
            bytes.extend_from_slice(data);
        };
        record(mcap::records::op::HEADER, &[0; 8]);
        let mut schema = vec![1, 0];
        schema.extend_from_slice(&0xF000_0000u32.to_le_bytes());
        schema.extend_from_slice(b"name");
        record(mcap::records::op::SCHEMA, &schema);
        let Err(e) = McapFile::from_bytes(bytes, Path::new("x.mcap")) else {
            panic!("a corrupt schema opened")
        };
        let e = e.to_string();
        assert!(e.contains("its name is longer than the record"), "{e}");
        assert_eq!(check_field_lengths(mcap::records::op::METADATA, &[0; 8]), Ok(()));
        assert_eq!(
            check_field_lengths(mcap::records::op::METADATA, &[0, 0, 0, 0, 9, 0, 0, 0, 1, 0]),
            Err("metadata")
        );
    }
    /// Found by fuzzing `McapFile::from_bytes`: a record inside an uncompressed chunk claiming more bytes than
    /// the rest of its chunk made the mcap crate's reader subtract past zero (a panic with overflow checks,
    /// the bytes after the chunk read as its records without); it is now a format error.
    #[test]
    fn a_record_overrunning_its_uncompressed_chunk_is_an_error() {
        let chunk = |records: &[u8]| {
            let mut c = vec![0; 16];
            c.extend_from_slice(&(records.len() as u64).to_le_bytes());
            c.extend_from_slice(&[0; 8]); // CRC 0 (unchecked) and no compression
            c.extend_from_slice(&(records.len() as u64).to_le_bytes());
            c.extend_from_slice(records);
            c
        };
        let mut overrun = vec![mcap::records::op::SCHEMA];
        overrun.extend_from_slice(&100u64.to_le_bytes());
        overrun.extend_from_slice(&[1, 0, 0, 0]);
        let mut bytes = mcap::MAGIC.to_vec();
        for (op, data) in
            [(mcap::records::op::HEADER, vec![0; 8]), (mcap::records::op::CHUNK, chunk(&overrun))]
        {
            bytes.push(op);
            bytes.extend_from_slice(&(data.len() as u64).to_le_bytes());
            bytes.extend_from_slice(&data);
        }
        bytes.extend_from_slice(&[0; 64]);
        let Err(e) = McapFile::from_bytes(bytes, Path::new("x.mcap")) else { panic!("the chunk opened") };
        let e = e.to_string();
        assert!(e.contains("a record (opcode 0x03) in it claims 100 bytes, 4 remain in the chunk"), "{e}");
        let short = check_chunk_framing(&chunk(&[2, 0, 0])).unwrap_err();
        assert!(short.contains("3 bytes at the end of its records"), "{short}");
        let mut whole = overrun[..9].to_vec();
        whole[1] = 4;
        whole.extend_from_slice(&[1, 0, 0, 0]);
        assert_eq!(check_chunk_framing(&chunk(&whole)), Ok(()));
        assert!(check_chunk_framing(&[0; 30]).unwrap_err().contains("cut short"));
    }

    use crate::msg::robot::RobotState;

    #[test]
    fn written_files_read_back_with_schemas_metadata_and_times() {
        let dir = std::env::temp_dir().join(format!("reach-recording-test-{}", std::process::id()));
        let path = dir.join("nested/test.mcap");
        let mut w = McapWriter::create(&path).unwrap();
        let states = w.add_cdr_channel::<RobotState>("reach/robot/lwr/state").unwrap();
        let schema = serde_json::json!({"type": "object", "properties": {"name": {"type": "string"}}});
        let events = w.add_json_channel("reach/teach/lwr/events", "reach/TeachEvent", &schema).unwrap();
        for k in 0..100u64 {
            let mut s = RobotState::zeroed(7);
            s.seq = k;
            s.time = k as f64 * 1e-3;
            s.q[2] = k as f64;
            w.write_cdr(states, &s, k * 1_000_000, k * 1_000_000 + 5).unwrap();
        }
        w.write_json(events, &serde_json::json!({"name": "start"}), 0, 0).unwrap();
        w.write_metadata("demonstration", BTreeMap::from([("name".into(), "reach-1".into())])).unwrap();
        let summary = w.finish().unwrap();
        assert_eq!((summary.messages, summary.channels, summary.metadata_records), (101, 2, 1));

        let f = McapFile::open(&path).unwrap();
        let channels = f.channels().unwrap();
        assert_eq!(channels.len(), 2);
        let state = channels.iter().find(|c| c.topic == "reach/robot/lwr/state").unwrap();
        assert_eq!(state.schema_name.as_deref(), Some(RobotState::TYPE_NAME));
        assert_eq!(state.schema_encoding.as_deref(), Some(ROS2MSG));
        assert_eq!((state.message_encoding.as_str(), state.messages), (CDR, 100));
        let ev = channels.iter().find(|c| c.topic == "reach/teach/lwr/events").unwrap();
        assert_eq!(ev.schema_encoding.as_deref(), Some(JSONSCHEMA));
        let decoded = f.cdr_messages::<RobotState>("reach/robot/lwr/state").unwrap();
        assert_eq!(decoded.len(), 100);
        assert_eq!((decoded[42].0, decoded[42].1.seq, decoded[42].1.q[2]), (42_000_000, 42, 42.0));
        let meta = f.metadata().unwrap();
        assert_eq!(meta, vec![("demonstration".into(), BTreeMap::from([("name".into(), "reach-1".into())]))]);
        // Chunks are lz4 and smaller than their content (100 states of 7 joints, mostly zeros).
        let mut chunks = 0;
        for record in mcap::read::LinearReader::new(&std::fs::read(&path).unwrap()).unwrap() {
            if let mcap::records::Record::Chunk { header, .. } = record.unwrap() {
                assert_eq!(header.compression, "lz4");
                assert!(header.compressed_size < header.uncompressed_size / 2, "{header:?}");
                chunks += 1;
            }
        }
        assert!(chunks >= 1);
        let err = f.messages("nope").unwrap_err().to_string();
        assert!(
            err.contains("no channel with topic \"nope\"") && err.contains("reach/robot/lwr/state"),
            "{err}"
        );
        // A file that is not MCAP, and a truncated one, are clear errors.
        std::fs::write(dir.join("bad.mcap"), b"time,q1\n0,1\n").unwrap();
        let err = McapFile::open(&dir.join("bad.mcap")).err().unwrap().to_string();
        assert!(err.contains("MCAP magic"), "{err}");
        let bytes = std::fs::read(&path).unwrap();
        let cut = McapFile::from_bytes(bytes[..bytes.len() / 2].to_vec(), Path::new("cut.mcap"));
        let err = cut.err().unwrap().to_string();
        assert!(err.contains("cut.mcap") && err.contains("ended in the middle"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
