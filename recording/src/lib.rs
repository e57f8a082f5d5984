//! MCAP recordings of a run.
//!
//! [`Recorder`] writes an MCAP file incrementally: zstd-compressed chunks,
//! each closed and flushed to the file at least every
//! [`Recorder::flush_every_ns`] of log time, so a file cut off by a crash
//! reads back up to its last closed chunk ([`read`]). Three kinds of
//! channel:
//!
//! - **raw** ([`Recorder::raw`]): a sample's bytes exactly as they crossed
//!   the shared memory, with a schema that names the layout (its
//!   `legservo.*` type name with version, size, byte order, fields), message
//!   encoding [`RAW_ENCODING`]. A replay reads these.
//! - **Foxglove** ([`Recorder::message`]): any of Foxglove's well-known
//!   schemas (`foxglove::messages`: `RawImage`, `CameraCalibration`,
//!   `FrameTransforms`, `SceneUpdate`, …), protobuf-encoded, which Foxglove
//!   and Rerun show as they are.
//! - **JSON** ([`Recorder::json`]): small structured values (joint states,
//!   errors, latencies) with a JSON schema, which a plot panel reads.
//!
//! Attachments and metadata hold what is not a time series (the effective
//! scenario, the summary). Log time is whatever clock the caller gives: the
//! simulated time in lockstep, the run's monotonic clock in real time.
//!
//! Knows MCAP and Foxglove's schemas; nothing of robots, samples' meaning,
//! iceoryx2 or the loop.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

pub mod live;
pub mod read;

pub use foxglove;
pub use live::Live;
pub use read::{read, visit, MessageRef, RecordedMessage, Recording};

/// Message encoding of the raw channels: the `#[repr(C)]` bytes of the
/// sample type their schema names.
pub const RAW_ENCODING: &str = "legservo.repr-c";
/// Schema encoding of the raw channels' layout descriptions (UTF-8 text).
pub const RAW_SCHEMA_ENCODING: &str = "legservo.layout";
/// The MCAP profile written in the header.
pub const PROFILE: &str = "legservo";

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("recording {path}: cannot create the file: {source}")]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("recording {path}: {source}")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    #[error("recording {path}: cannot encode a {topic} message: {message}")]
    Encode { path: PathBuf, topic: String, message: String },
    #[error("recording {path}: topic {topic} was opened with schema {first}, now written with {now}")]
    SchemaChanged { path: PathBuf, topic: String, first: String, now: String },
    #[error("live view: {message}")]
    Live { message: String },
}

/// A JSON channel's schema: its name and JSON-schema text.
#[derive(Debug, Clone, Copy)]
pub struct JsonSchema {
    pub name: &'static str,
    pub schema: &'static str,
}

struct Channel {
    id: u16,
    schema: String,
    schema_encoding: String,
    schema_data: Vec<u8>,
    message_encoding: String,
    sequence: u32,
}

/// An MCAP file being written (and, with a [`Live`] view, served); see the
/// crate's documentation.
pub struct Recorder<W: Write + Seek> {
    /// `None`: a live view only.
    mcap: Option<mcap::Writer<W>>,
    live: Option<Live>,
    path: PathBuf,
    channels: HashMap<String, Channel>,
    buf: Vec<u8>,
    /// Close the open chunk when a message's log time is this far past the
    /// last flush (ns).
    pub flush_every_ns: u64,
    last_flush_ns: Option<u64>,
    messages: u64,
}

/// Chunks are closed at this size even between flushes (bytes, before compression).
const CHUNK_BYTES: u64 = 4 << 20;

impl Recorder<BufWriter<File>> {
    /// Creates (or replaces) `path`, readable and writable by its owner only.
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        let mut options = std::fs::OpenOptions::new();
        options.write(true).create(true).truncate(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
        let file = options.open(path).map_err(|source| RecordError::Create { path: path.to_path_buf(), source })?;
        Self::new(BufWriter::with_capacity(1 << 20, file), path)
    }

    /// No file: every message to `live` only.
    pub fn live_only(live: Live) -> Self {
        Self {
            mcap: None,
            live: Some(live),
            path: PathBuf::from("live view"),
            channels: HashMap::new(),
            buf: Vec::new(),
            flush_every_ns: 100_000_000,
            last_flush_ns: None,
            messages: 0,
        }
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// A recording into `writer`; `path` names it in errors.
    pub fn new(writer: W, path: &Path) -> Result<Self, RecordError> {
        let mcap = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(concat!("legservo-recording ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .chunk_size(Some(CHUNK_BYTES))
            .create(writer)
            .map_err(|source| RecordError::Mcap { path: path.to_path_buf(), source })?;
        Ok(Self {
            mcap: Some(mcap),
            live: None,
            path: path.to_path_buf(),
            channels: HashMap::new(),
            buf: Vec::new(),
            flush_every_ns: 100_000_000,
            last_flush_ns: None,
            messages: 0,
        })
    }

    /// Serves every message on `live` too.
    pub fn with_live(mut self, live: Live) -> Self {
        self.live = Some(live);
        self
    }

    /// The live view's address, when there is one.
    pub fn live_url(&self) -> Option<&str> {
        self.live.as_ref().map(Live::url)
    }

    /// Blocks until a viewer is connected to the live view, if there is one.
    pub fn wait_for_viewer(&self) {
        if let Some(live) = &self.live {
            live.wait_for_viewer();
        }
    }

    /// The messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// The channel of `topic`, added with its schema on first use.
    fn channel(
        &mut self,
        topic: &str,
        schema: (&str, &str, &[u8]),
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(u16, u32), RecordError> {
        match self.known_channel(topic, schema.0)? {
            Some(c) => Ok(c),
            None => self.add_channel(topic, schema, message_encoding, metadata),
        }
    }

    /// The id and next sequence number of `topic`'s channel, if it has one
    /// (whose schema must be `schema_name`).
    fn known_channel(&mut self, topic: &str, schema_name: &str) -> Result<Option<(u16, u32)>, RecordError> {
        let Some(c) = self.channels.get_mut(topic) else { return Ok(None) };
        if c.schema != schema_name {
            return Err(RecordError::SchemaChanged {
                path: self.path.clone(),
                topic: topic.into(),
                first: c.schema.clone(),
                now: schema_name.into(),
            });
        }
        c.sequence += 1;
        Ok(Some((c.id, c.sequence)))
    }

    fn add_channel(
        &mut self,
        topic: &str,
        schema: (&str, &str, &[u8]),
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(u16, u32), RecordError> {
        let id = match self.mcap.as_mut() {
            Some(mcap) => {
                let path = self.path.clone();
                let err = |source| RecordError::Mcap { path: path.clone(), source };
                let schema_id = mcap.add_schema(schema.0, schema.1, schema.2).map_err(err)?;
                mcap.add_channel(schema_id, topic, message_encoding, metadata).map_err(err)?
            }
            None => 0,
        };
        let channel = Channel {
            id,
            schema: schema.0.into(),
            schema_encoding: schema.1.into(),
            schema_data: schema.2.to_vec(),
            message_encoding: message_encoding.into(),
            sequence: 0,
        };
        self.channels.insert(topic.into(), channel);
        Ok((id, 0))
    }

    fn write(&mut self, topic: &str, channel: (u16, u32), log_ns: u64, publish_ns: u64) -> Result<(), RecordError> {
        if let (Some(live), Some(c)) = (self.live.as_mut(), self.channels.get(topic)) {
            let schema = (c.schema.as_str(), c.schema_encoding.as_str(), c.schema_data.as_slice());
            live.log(topic, schema, &c.message_encoding, log_ns, &self.buf);
        }
        let header = mcap::records::MessageHeader {
            channel_id: channel.0,
            sequence: channel.1,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        let path = self.path.clone();
        if let Some(mcap) = self.mcap.as_mut() {
            mcap.write_to_known_channel(&header, &self.buf).map_err(|source| RecordError::Mcap { path, source })?;
        }
        self.messages += 1;
        match self.last_flush_ns {
            None => self.last_flush_ns = Some(log_ns),
            Some(last) if log_ns.saturating_sub(last) >= self.flush_every_ns => {
                self.flush()?;
                self.last_flush_ns = Some(log_ns);
            }
            Some(_) => {}
        }
        Ok(())
    }

    /// Closes the open chunk and flushes the file: everything written so
    /// far survives a crash.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let path = self.path.clone();
        match self.mcap.as_mut() {
            Some(mcap) => mcap.flush().map_err(|source| RecordError::Mcap { path, source }),
            None => Ok(()),
        }
    }

    /// A raw sample: `parts` concatenated (a frame's header and pixels),
    /// on `topic` whose schema is `type_name` described by `layout`.
    pub fn raw(
        &mut self,
        topic: &str,
        type_name: &str,
        layout: impl FnOnce() -> String,
        log_ns: u64,
        publish_ns: u64,
        parts: &[&[u8]],
    ) -> Result<(), RecordError> {
        let channel = match self.known_channel(topic, type_name)? {
            Some(c) => c,
            None => {
                let metadata = BTreeMap::from([("layout".to_string(), type_name.to_string())]);
                let schema = (type_name, RAW_SCHEMA_ENCODING, layout().into_bytes());
                self.add_channel(topic, (schema.0, schema.1, &schema.2), RAW_ENCODING, &metadata)?
            }
        };
        self.buf.clear();
        for p in parts {
            self.buf.extend_from_slice(p);
        }
        self.write(topic, channel, log_ns, publish_ns)
    }

    /// A message in one of Foxglove's schemas (protobuf).
    pub fn message<M: foxglove::Encode>(&mut self, topic: &str, log_ns: u64, msg: &M) -> Result<(), RecordError> {
        let Some(schema) = M::get_schema() else {
            return Err(RecordError::Encode {
                path: self.path.clone(),
                topic: topic.into(),
                message: "the message type has no schema".into(),
            });
        };
        let channel = self.channel(
            topic,
            (&schema.name, &schema.encoding, &schema.data),
            &M::get_message_encoding(),
            &BTreeMap::new(),
        )?;
        self.buf.clear();
        if let Some(n) = msg.encoded_len() {
            self.buf.reserve(n);
        }
        if let Err(e) = msg.encode(&mut self.buf) {
            return Err(RecordError::Encode { path: self.path.clone(), topic: topic.into(), message: e.to_string() });
        }
        self.write(topic, channel, log_ns, log_ns)
    }

    /// A value as JSON under `schema`.
    pub fn json<T: serde::Serialize>(
        &mut self,
        topic: &str,
        schema: JsonSchema,
        log_ns: u64,
        value: &T,
    ) -> Result<(), RecordError> {
        let channel =
            self.channel(topic, (schema.name, "jsonschema", schema.schema.as_bytes()), "json", &BTreeMap::new())?;
        self.buf.clear();
        if let Err(e) = serde_json::to_writer(&mut self.buf, value) {
            return Err(RecordError::Encode { path: self.path.clone(), topic: topic.into(), message: e.to_string() });
        }
        self.write(topic, channel, log_ns, log_ns)
    }

    /// An attachment (a file's contents: the scenario, the summary).
    pub fn attach(&mut self, name: &str, media_type: &str, log_ns: u64, data: &[u8]) -> Result<(), RecordError> {
        let attachment = mcap::Attachment {
            log_time: log_ns,
            create_time: log_ns,
            name: name.into(),
            media_type: media_type.into(),
            data: std::borrow::Cow::Borrowed(data),
        };
        if let Some(mcap) = self.mcap.as_mut() {
            let path = self.path.clone();
            mcap.attach(&attachment).map_err(|source| RecordError::Mcap { path, source })?;
        }
        self.flush()
    }

    /// A metadata record (string pairs).
    pub fn metadata(&mut self, name: &str, pairs: BTreeMap<String, String>) -> Result<(), RecordError> {
        let metadata = mcap::records::Metadata { name: name.into(), metadata: pairs };
        match self.mcap.as_mut() {
            Some(mcap) => {
                let path = self.path.clone();
                mcap.write_metadata(&metadata).map_err(|source| RecordError::Mcap { path, source })
            }
            None => Ok(()),
        }
    }

    /// Writes the summary section and the footer, and flushes the file.
    pub fn finish(mut self) -> Result<u64, RecordError> {
        let (path, messages) = (self.path.clone(), self.messages);
        if let Some(mut mcap) = self.mcap.take() {
            mcap.finish().map_err(|source| RecordError::Mcap { path: path.clone(), source })?;
            let mut inner = mcap.into_inner();
            inner.flush().map_err(|e| RecordError::Mcap { path, source: e.into() })?;
        }
        Ok(messages)
    }
}
