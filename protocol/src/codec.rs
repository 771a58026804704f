//! The one codec of reach.
//!
//! * **High-rate streams** (robot state, command, disturbance, tracking error) are OMG CDR, little endian,
//!   exactly as ROS 2 serialises the `.msg` definitions each type carries in [`CdrMessage::SCHEMA`]. Foxglove,
//!   rosbags and ROS 2 tools decode them with no code of ours, and MCAP recordings embed the same schema.
//!   Encoding and decoding reuse caller-owned buffers, so a 1 kHz loop allocates nothing once warm.
//! * **Query payloads and replies** are JSON (`serde`), each type documented in `docs/protocol.md`.
//!
//! Every sample carries its zenoh [`Encoding`]: `application/cdr;<ros type name>` or
//! `application/json;<schema name>`; [`cdr_encoding`] and [`json_encoding`] build them.

use serde::{de::DeserializeOwned, Serialize};
use zenoh::bytes::Encoding;

use crate::error::ProtocolError;

/// CDR encapsulation header for little-endian plain CDR (`CDR_LE`), as ROS 2 writes it.
const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Writes CDR into a reusable byte buffer. Alignment is relative to the end of the encapsulation header.
#[derive(Default, Debug)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    pub fn new() -> Self {
        Self::default()
    }
    /// Start a new message, keeping the buffer's capacity.
    pub fn begin(&mut self) {
        self.buf.clear();
        self.buf.extend_from_slice(&CDR_LE_HEADER);
    }
    fn align(&mut self, n: usize) {
        let off = self.buf.len() - CDR_LE_HEADER.len();
        let pad = (n - off % n) % n;
        self.buf.extend(std::iter::repeat_n(0u8, pad));
    }
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// `float64[]`: a u32 length, then the elements.
    pub fn f64_seq(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        for &x in v {
            self.f64(x);
        }
    }
    /// `uint8[]`: a u32 length, then the bytes.
    pub fn u8_seq(&mut self, v: &[u8]) {
        self.u32(v.len() as u32);
        self.buf.extend_from_slice(v);
    }
    /// `string`: a u32 length including the terminating NUL, the bytes, the NUL.
    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    /// The encoded message (header included).
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }
}

/// Reads CDR from a byte slice; every read is bounds-checked and reports the field it failed on.
pub struct CdrReader<'a> {
    buf: &'a [u8],
    pos: usize,
    type_name: &'static str,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header (little-endian plain CDR only).
    pub fn new(buf: &'a [u8], type_name: &'static str) -> Result<Self, ProtocolError> {
        if buf.len() < 4 {
            return Err(ProtocolError::decode(
                type_name,
                format!("{} bytes, shorter than the CDR header", buf.len()),
            ));
        }
        if buf[..2] != CDR_LE_HEADER[..2] {
            return Err(ProtocolError::decode(
                type_name,
                format!("CDR representation {:02x}{:02x}; only CDR_LE (0001) is accepted", buf[0], buf[1]),
            ));
        }
        Ok(Self { buf, pos: 4, type_name })
    }
    fn err(&self, field: &str, what: &str) -> ProtocolError {
        ProtocolError::decode(self.type_name, format!("field `{field}`: {what} at byte {}", self.pos))
    }
    fn align(&mut self, n: usize) {
        let off = self.pos - CDR_LE_HEADER.len();
        self.pos += (n - off % n) % n;
    }
    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], ProtocolError> {
        if self.pos + n > self.buf.len() {
            return Err(self.err(field, "payload ends early"));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    pub fn u8(&mut self, field: &str) -> Result<u8, ProtocolError> {
        Ok(self.take(1, field)?[0])
    }
    pub fn u32(&mut self, field: &str) -> Result<u32, ProtocolError> {
        self.align(4);
        Ok(u32::from_le_bytes(self.take(4, field)?.try_into().expect("4 bytes")))
    }
    pub fn u64(&mut self, field: &str) -> Result<u64, ProtocolError> {
        self.align(8);
        Ok(u64::from_le_bytes(self.take(8, field)?.try_into().expect("8 bytes")))
    }
    pub fn f64(&mut self, field: &str) -> Result<f64, ProtocolError> {
        self.align(8);
        Ok(f64::from_le_bytes(self.take(8, field)?.try_into().expect("8 bytes")))
    }
    fn seq_len(&mut self, field: &str, elem: usize) -> Result<usize, ProtocolError> {
        let n = self.u32(field)? as usize;
        // A length that cannot fit in the rest of the payload is garbage: refuse before allocating.
        if n.saturating_mul(elem) > self.buf.len().saturating_sub(self.pos) {
            return Err(self.err(field, &format!("sequence length {n} exceeds the payload")));
        }
        Ok(n)
    }
    /// `float64[]` into a reusable vector (cleared first; no allocation once its capacity suffices).
    pub fn f64_seq_into(&mut self, field: &str, out: &mut Vec<f64>) -> Result<(), ProtocolError> {
        let n = self.seq_len(field, 8)?;
        out.clear();
        for _ in 0..n {
            out.push(self.f64(field)?);
        }
        Ok(())
    }
    /// `uint8[]` into a reusable vector.
    pub fn u8_seq_into(&mut self, field: &str, out: &mut Vec<u8>) -> Result<(), ProtocolError> {
        let n = self.seq_len(field, 1)?;
        out.clear();
        out.extend_from_slice(self.take(n, field)?);
        Ok(())
    }
    /// `string` into a reusable string.
    pub fn string_into(&mut self, field: &str, out: &mut String) -> Result<(), ProtocolError> {
        let n = self.seq_len(field, 1)?;
        if n == 0 {
            return Err(self.err(field, "string without its terminating NUL"));
        }
        let bytes = self.take(n, field)?;
        let s = std::str::from_utf8(&bytes[..n - 1]).map_err(|_| self.err(field, "string is not UTF-8"))?;
        out.clear();
        out.push_str(s);
        Ok(())
    }
    /// Fails unless every byte has been consumed (trailing bytes mean a schema mismatch).
    pub fn finish(&self) -> Result<(), ProtocolError> {
        // ROS 2 may pad a message to a multiple of 4 bytes.
        if self.buf.len() - self.pos >= 4 {
            return Err(ProtocolError::decode(
                self.type_name,
                format!("{} trailing bytes after the last field", self.buf.len() - self.pos),
            ));
        }
        Ok(())
    }
}

/// A message carried as CDR on a high-rate stream.
pub trait CdrMessage: Default {
    /// ROS 2 type name, e.g. `reach_msgs/msg/RobotState`; it is also the zenoh encoding's schema.
    const TYPE_NAME: &'static str;
    /// The ROS 2 `.msg` definition (what Foxglove and MCAP readers use to decode).
    const SCHEMA: &'static str;
    /// Serialise the fields (after [`CdrWriter::begin`], which [`encode_cdr`] calls).
    fn write_fields(&self, w: &mut CdrWriter);
    /// Deserialise the fields into `self`, reusing its buffers.
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError>;
}

/// Encode `msg` into `w` (reusing its buffer) and return the bytes.
pub fn encode_cdr<'w, M: CdrMessage>(msg: &M, w: &'w mut CdrWriter) -> &'w [u8] {
    w.begin();
    msg.write_fields(w);
    w.bytes()
}

/// Decode a CDR payload into `msg`, reusing its buffers.
pub fn decode_cdr_into<M: CdrMessage>(bytes: &[u8], msg: &mut M) -> Result<(), ProtocolError> {
    let mut r = CdrReader::new(bytes, M::TYPE_NAME)?;
    msg.read_fields(&mut r)?;
    r.finish()
}

/// Decode a CDR payload into a new message.
pub fn decode_cdr<M: CdrMessage>(bytes: &[u8]) -> Result<M, ProtocolError> {
    let mut m = M::default();
    decode_cdr_into(bytes, &mut m)?;
    Ok(m)
}

/// The zenoh encoding of a CDR message type: `application/cdr;reach_msgs/msg/X`.
pub fn cdr_encoding<M: CdrMessage>() -> Encoding {
    Encoding::APPLICATION_CDR.with_schema(M::TYPE_NAME)
}

/// The zenoh encoding of a JSON payload: `application/json;reach/<schema>`.
pub fn json_encoding(schema: &str) -> Encoding {
    Encoding::APPLICATION_JSON.with_schema(schema)
}

/// Encode a query payload or reply as JSON.
pub fn encode_json<T: Serialize>(value: &T) -> Vec<u8> {
    // Serialising plain data types to JSON cannot fail: every message type is maps, numbers and strings.
    serde_json::to_vec(value).expect("message types serialise to JSON")
}

/// Decode a JSON query payload or reply, naming the type on error.
pub fn decode_json<T: DeserializeOwned>(bytes: &[u8], type_name: &'static str) -> Result<T, ProtocolError> {
    serde_json::from_slice(bytes).map_err(|e| ProtocolError::decode(type_name, e.to_string()))
}

thread_local! {
    /// Each CDR type's encoding, built once per thread: building one allocates (zenoh boxes the schema),
    /// comparing one does not, and the 1 kHz loops check every sample they decode.
    static CDR_ENCODINGS: std::cell::RefCell<Vec<(&'static str, Encoding)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// Whether a sample's encoding is acceptable for `M`: `application/cdr` with `M`'s schema or no schema.
/// Allocation-free when it is (after the first check of `M` on a thread).
pub fn check_cdr_encoding<M: CdrMessage>(enc: &Encoding) -> Result<(), ProtocolError> {
    // zenoh carries an encoding as its id and schema, so equal values are equal strings.
    let matches = *enc == Encoding::APPLICATION_CDR
        || CDR_ENCODINGS.with_borrow_mut(|known| {
            match known.iter().find(|(name, _)| *name == M::TYPE_NAME) {
                Some((_, e)) => e == enc,
                None => {
                    let e = cdr_encoding::<M>();
                    let matches = e == *enc;
                    known.push((M::TYPE_NAME, e));
                    matches
                }
            }
        });
    if matches {
        return Ok(());
    }
    let expected = cdr_encoding::<M>();
    let s = enc.to_string();
    if s == expected.to_string() || s == Encoding::APPLICATION_CDR.to_string() {
        Ok(())
    } else {
        Err(ProtocolError::Encoding { type_name: M::TYPE_NAME, found: s, expected: expected.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_is_relative_to_the_header() {
        let mut w = CdrWriter::new();
        w.begin();
        w.u8(7);
        w.f64(1.5);
        // header(4) + u8(1) + pad(7) + f64(8)
        assert_eq!(w.bytes().len(), 20);
        let mut r = CdrReader::new(w.bytes(), "t").unwrap();
        assert_eq!(r.u8("a").unwrap(), 7);
        assert_eq!(r.f64("b").unwrap(), 1.5);
        r.finish().unwrap();
    }

    #[test]
    fn truncated_and_bogus_payloads_are_errors_not_panics() {
        let mut w = CdrWriter::new();
        w.begin();
        w.f64_seq(&[1.0, 2.0, 3.0]);
        let bytes = w.bytes().to_vec();
        let mut out = Vec::new();
        for cut in 0..bytes.len() {
            let r = CdrReader::new(&bytes[..cut], "t").and_then(|mut r| r.f64_seq_into("x", &mut out));
            assert!(r.is_err(), "cut at {cut} must fail");
        }
        // A huge announced length is refused before allocating.
        let mut huge = CDR_LE_HEADER.to_vec();
        huge.extend_from_slice(&u32::MAX.to_le_bytes());
        let err = CdrReader::new(&huge, "t").unwrap().f64_seq_into("x", &mut out).unwrap_err();
        assert!(err.to_string().contains("exceeds the payload"), "{err}");
        // Big-endian or garbage headers are refused.
        assert!(CdrReader::new(&[0, 0, 0, 0, 1], "t").is_err());
    }
}
