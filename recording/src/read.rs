//! Reading a recording back, whole or up to where a crash cut it off.

use std::collections::{BTreeMap, HashMap};

use mcap::records::Record;

/// One message of a recording, with its channel's topic and schema name.
#[derive(Debug, Clone)]
pub struct RecordedMessage {
    pub topic: String,
    pub schema: String,
    pub message_encoding: String,
    pub sequence: u32,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    pub data: Vec<u8>,
}

/// What a recording holds, in file order.
#[derive(Debug, Default)]
pub struct Recording {
    pub profile: String,
    pub messages: Vec<RecordedMessage>,
    /// Attachments by name (the last one of a name wins).
    pub attachments: BTreeMap<String, Vec<u8>>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Schema text by schema name (the raw channels' layouts).
    pub schemas: BTreeMap<String, Vec<u8>>,
    /// Where reading stopped early, and why: a file cut off by a crash
    /// reads up to its last complete chunk.
    pub cut_off: Option<String>,
    /// The file ended with its footer and closing magic.
    pub complete: bool,
    /// A whole chunk (or record) in the file that does not decode: its
    /// checksum, its compression or its records are wrong. Unlike a cut-off
    /// tail, this is damage, not a crash; reading stops there.
    pub damaged: Option<String>,
}

impl Recording {
    /// The messages on `topic`, in order.
    pub fn topic<'a>(&'a self, topic: &'a str) -> impl Iterator<Item = &'a RecordedMessage> + 'a {
        self.messages.iter().filter(move |m| m.topic == topic)
    }

    /// Every topic with its message count.
    pub fn counts(&self) -> BTreeMap<&str, usize> {
        let mut out = BTreeMap::new();
        for m in &self.messages {
            *out.entry(m.topic.as_str()).or_insert(0) += 1;
        }
        out
    }
}

/// A message as [`visit`] hands it over, borrowed from the file's
/// decompressed chunk.
#[derive(Debug, Clone, Copy)]
pub struct MessageRef<'a> {
    pub topic: &'a str,
    pub schema: &'a str,
    pub message_encoding: &'a str,
    pub sequence: u32,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    pub data: &'a [u8],
}

impl MessageRef<'_> {
    fn to_owned(self) -> RecordedMessage {
        RecordedMessage {
            topic: self.topic.into(),
            schema: self.schema.into(),
            message_encoding: self.message_encoding.into(),
            sequence: self.sequence,
            log_time_ns: self.log_time_ns,
            publish_time_ns: self.publish_time_ns,
            data: self.data.to_vec(),
        }
    }
}

/// Reads every record of `bytes` it can: a complete file to its footer, a
/// truncated one up to its last complete chunk (`cut_off` says where it
/// stopped). Only a file that is not MCAP at all is an error.
pub fn read(bytes: &[u8]) -> Result<Recording, String> {
    let mut messages = Vec::new();
    let mut out = visit(bytes, |m| {
        messages.push(m.to_owned());
        true
    })?;
    out.messages = messages;
    Ok(out)
}

/// As [`read`], handing each message to `on` in file order instead of
/// keeping it (a recording of frames can be far larger than memory once
/// decompressed); `on` returns `false` to stop. The result holds
/// everything but the messages.
pub fn visit(bytes: &[u8], mut on: impl FnMut(MessageRef<'_>) -> bool) -> Result<Recording, String> {
    if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
        return Err("not an MCAP file (no opening magic)".into());
    }
    let mut v = Visitor { out: Recording::default(), schemas: HashMap::new(), channels: HashMap::new() };
    // The sans-I/O reader, fed from the buffer, hands chunks over whole;
    // they are decompressed here into one reused buffer (a fresh buffer per
    // chunk costs a page fault per 4 KiB), and their records borrowed.
    let options = mcap::sans_io::LinearReaderOptions { emit_chunks: true, ..Default::default() };
    let mut reader = mcap::sans_io::LinearReader::new_with_options(options);
    let mut chunk = Vec::new();
    let mut zstd = None;
    let mut rest = bytes;
    loop {
        // An error of the reader itself is a file that ends inside a
        // record (a crash's cut); one on a record it handed over whole is damage.
        let record = match reader.next_event() {
            None => break,
            Some(Err(e)) => {
                v.out.cut_off = Some(e.to_string());
                break;
            }
            Some(Ok(mcap::sans_io::LinearReadEvent::ReadRequest(need))) => {
                let len = need.min(rest.len());
                reader.insert(len).copy_from_slice(&rest[..len]);
                reader.notify_read(len);
                rest = &rest[len..];
                continue;
            }
            Some(Ok(mcap::sans_io::LinearReadEvent::Record { data, opcode })) => {
                mcap::parse_record(opcode, data).map_err(|e| e.to_string())
            }
        };
        let go_on = match record {
            Err(e) => Err(e),
            Ok(Record::Chunk { header, data }) => unpack(&header, &data, &mut chunk, &mut zstd).and_then(|records| {
                let mut go_on = true;
                for record in ChunkRecords(records) {
                    go_on = v.handle(record?, &mut on)?;
                    if !go_on {
                        break;
                    }
                }
                Ok(go_on)
            }),
            Ok(record) => v.handle(record, &mut on),
        };
        match go_on {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                v.out.damaged = Some(e);
                break;
            }
        }
    }
    Ok(v.out)
}

/// A chunk's records, decompressed into `buf`.
fn unpack<'b>(
    header: &mcap::records::ChunkHeader,
    data: &'b [u8],
    buf: &'b mut Vec<u8>,
    zstd: &mut Option<zstd::bulk::Decompressor<'static>>,
) -> Result<&'b [u8], String> {
    /// A chunk larger than this is refused (untrusted sizes).
    const MAX_CHUNK: u64 = 1 << 30;
    match header.compression.as_str() {
        "" => checked(header, data),
        "zstd" if header.uncompressed_size <= MAX_CHUNK => {
            if zstd.is_none() {
                *zstd = Some(zstd::bulk::Decompressor::new().map_err(|e| e.to_string())?);
            }
            let z = zstd.as_mut().ok_or("no zstd decompressor")?;
            buf.clear();
            buf.reserve(header.uncompressed_size as usize);
            let n = z.decompress_to_buffer(data, buf).map_err(|e| format!("a chunk does not decompress: {e}"))?;
            if n as u64 != header.uncompressed_size {
                return Err(format!("a chunk decompresses to {n} bytes, its header says {}", header.uncompressed_size));
            }
            checked(header, &buf[..])
        }
        "zstd" => Err(format!("a chunk of {} bytes is larger than this reader takes", header.uncompressed_size)),
        other => Err(format!("chunk compression {other:?} is not supported (zstd or none)")),
    }
}

/// `records` if they match the chunk's CRC-32 (0 in the header: none written).
fn checked<'b>(header: &mcap::records::ChunkHeader, records: &'b [u8]) -> Result<&'b [u8], String> {
    let crc = crc32fast::hash(records);
    if header.uncompressed_crc != 0 && crc != header.uncompressed_crc {
        return Err(format!(
            "a chunk's records have CRC-32 {crc:08x}, its header says {:08x}",
            header.uncompressed_crc
        ));
    }
    Ok(records)
}

/// The records of an uncompressed chunk: opcode, u64 length, body.
struct ChunkRecords<'a>(&'a [u8]);

impl<'a> Iterator for ChunkRecords<'a> {
    type Item = Result<Record<'a>, String>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.0.is_empty() {
            return None;
        }
        let Some((head, rest)) = self.0.split_at_checked(9) else {
            self.0 = &[];
            return Some(Err("a chunk ends inside a record header".into()));
        };
        let mut len = [0u8; 8];
        len.copy_from_slice(&head[1..9]);
        let len = u64::from_le_bytes(len);
        let Some((body, rest)) = usize::try_from(len).ok().and_then(|n| rest.split_at_checked(n)) else {
            self.0 = &[];
            return Some(Err(format!("a chunk's record of {len} bytes runs past its end")));
        };
        self.0 = rest;
        Some(mcap::parse_record(head[0], body).map_err(|e| e.to_string()))
    }
}

struct Visitor {
    out: Recording,
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, (String, String, String)>,
}

impl Visitor {
    /// Takes one record; `Ok(false)`: the caller asked to stop.
    fn handle(&mut self, record: Record<'_>, on: &mut impl FnMut(MessageRef<'_>) -> bool) -> Result<bool, String> {
        match record {
            Record::Header(h) => self.out.profile = h.profile,
            Record::Schema { header, data } => {
                self.out.schemas.insert(header.name.clone(), data.into_owned());
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let schema = self.schemas.get(&c.schema_id).cloned().unwrap_or_default();
                self.channels.insert(c.id, (c.topic, schema, c.message_encoding));
            }
            Record::Message { header, data } => {
                let Some((topic, schema, encoding)) = self.channels.get(&header.channel_id) else {
                    return Err(format!("message on unknown channel {}", header.channel_id));
                };
                let message = MessageRef {
                    topic,
                    schema,
                    message_encoding: encoding,
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    publish_time_ns: header.publish_time,
                    data: &data,
                };
                return Ok(on(message));
            }
            Record::Attachment { header, data, .. } => {
                self.out.attachments.insert(header.name, data.into_owned());
            }
            Record::Metadata(m) => {
                self.out.metadata.insert(m.name, m.metadata);
            }
            Record::Footer(_) => self.out.complete = true,
            _ => {}
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;
    use std::path::Path;

    use super::*;
    use crate::{JsonSchema, Recorder};

    const VALUE: JsonSchema = JsonSchema { name: "test.Value", schema: r#"{"type":"object"}"# };

    fn recording(n: u64) -> Vec<u8> {
        let mut cursor = Cursor::new(Vec::new());
        {
            let mut r = Recorder::new(&mut cursor, Path::new("mem.mcap")).unwrap();
            r.attach("scenario.toml", "application/toml", 0, b"name = 'x'").unwrap();
            for k in 0..n {
                r.raw("/raw/x", "test.X.v1", || "u64 k".into(), k, k, &[&k.to_le_bytes(), b"!"]).unwrap();
                r.json("/value", VALUE, k, &serde_json::json!({ "k": k })).unwrap();
                let img = foxglove::messages::RawImage {
                    width: 2,
                    height: 1,
                    encoding: "mono8".into(),
                    step: 2,
                    data: vec![1u8, 2].into(),
                    ..Default::default()
                };
                r.message("/image", k, &img).unwrap();
            }
            r.metadata("run", BTreeMap::from([("robot".into(), "x".into())])).unwrap();
            assert!(r.json("/raw/x", VALUE, n, &1).is_err(), "a topic keeps its schema");
            r.finish().unwrap();
        }
        cursor.into_inner()
    }

    fn recording_bytes(n: u64) -> Vec<u8> {
        let mut cursor = Cursor::new(Vec::new());
        {
            let mut r = Recorder::new(&mut cursor, Path::new("mem.mcap")).unwrap();
            r.flush_every_ns = 10;
            r.attach("scenario.toml", "application/toml", 0, b"name = 'x'").unwrap();
            for k in 0..n {
                r.raw("/raw/x", "test.X.v1", || "u64 k".into(), k, k, &[&k.to_le_bytes(), b"!"]).unwrap();
                r.json("/value", VALUE, k, &serde_json::json!({ "k": k })).unwrap();
            }
            r.metadata("run", BTreeMap::from([("robot".into(), "x".into())])).unwrap();
            r.finish().unwrap();
        }
        cursor.into_inner()
    }

    #[test]
    fn a_recording_reads_back_whole() {
        let bytes = recording(100);
        let rec = read(&bytes).unwrap();
        assert_eq!(rec.counts().get("/image"), Some(&100));
        assert_eq!(rec.topic("/image").next().unwrap().schema, "foxglove.RawImage");
        assert!(rec.complete && rec.cut_off.is_none(), "{:?}", rec.cut_off);
        assert_eq!(rec.profile, crate::PROFILE);
        assert_eq!(rec.counts().get("/raw/x"), Some(&100));
        assert_eq!(rec.counts().get("/value"), Some(&100));
        let raw: Vec<_> = rec.topic("/raw/x").collect();
        assert_eq!(raw[7].data, [7u64.to_le_bytes().as_slice(), b"!"].concat());
        assert_eq!(raw[7].sequence, 7);
        assert_eq!(raw[7].schema, "test.X.v1");
        assert_eq!(rec.schemas["test.X.v1"], b"u64 k");
        assert_eq!(rec.attachments["scenario.toml"], b"name = 'x'");
        assert_eq!(rec.metadata["run"]["robot"], "x");
        let v: serde_json::Value = serde_json::from_slice(&rec.topic("/value").nth(3).unwrap().data).unwrap();
        assert_eq!(v["k"], 3);
    }

    #[test]
    fn a_cut_off_recording_reads_up_to_its_last_chunk() {
        let bytes = recording_bytes(1000);
        let whole = read(&bytes).unwrap().messages.len();
        let mut seen = Vec::new();
        for cut in [bytes.len() * 3 / 4, bytes.len() / 2, bytes.len() / 5] {
            let rec = read(&bytes[..cut]).unwrap();
            assert!(!rec.complete && rec.cut_off.is_some(), "cut at {cut}");
            assert!(rec.messages.len() < whole && !rec.messages.is_empty(), "cut at {cut}: {}", rec.messages.len());
            // what is read is a prefix, in order
            let times: Vec<u64> = rec.topic("/raw/x").map(|m| m.log_time_ns).collect();
            assert_eq!(times, (0..times.len() as u64).collect::<Vec<_>>());
            assert_eq!(rec.attachments["scenario.toml"], b"name = 'x'");
            seen.push(rec.messages.len());
        }
        assert!(seen.windows(2).all(|w| w[0] > w[1]), "{seen:?}");
        assert!(read(b"not mcap").is_err());
    }
}
