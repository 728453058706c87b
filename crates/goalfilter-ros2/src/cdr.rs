//! CDR, the byte layout of ROS 2 messages on the wire (OMG's Common Data Representation as
//! Fast-CDR writes it for `rmw_zenoh`): a 4-byte encapsulation header (`00 01 00 00`, little
//! endian), then every field in order, each primitive aligned to its own size counted from the
//! end of the header; strings as a `u32` length that counts the closing NUL, the bytes and the
//! NUL; sequences as a `u32` count and their elements; fixed arrays as their elements alone.
//!
//! [`CdrWriter`] writes into a buffer it keeps, so a publisher that reuses one writer allocates
//! nothing once the buffer has grown to its message's size. [`CdrReader`] checks every length
//! against what is left, so a truncated or hostile payload is an error, never a panic or a huge
//! allocation.

use crate::error::{Result, Ros2Error};

/// The encapsulation header of little-endian plain CDR.
pub const HEADER_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Writes one message at a time into a reused buffer.
#[derive(Debug, Default, Clone)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl CdrWriter {
    /// A writer with room for `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            buf: Vec::with_capacity(capacity),
        }
    }

    /// Starts a new message: clears the buffer and writes the header.
    pub fn begin(&mut self) -> &mut Self {
        self.buf.clear();
        self.buf.extend_from_slice(&HEADER_LE);
        self
    }

    /// The message written so far, header included.
    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }

    fn align(&mut self, n: usize) {
        let body = self.buf.len().saturating_sub(HEADER_LE.len());
        let pad = (n - body % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// A `bool`.
    pub fn bool(&mut self, v: bool) -> &mut Self {
        self.buf.push(u8::from(v));
        self
    }

    /// A `uint8` (or `byte`, `char`).
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.buf.push(v);
        self
    }

    /// An `int8`.
    pub fn i8(&mut self, v: i8) -> &mut Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `float32`.
    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// An `int64`.
    pub fn i64(&mut self, v: i64) -> &mut Self {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A sequence's length (the count of elements that follow).
    pub fn len(&mut self, n: usize) -> &mut Self {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX))
    }

    /// A `string`.
    pub fn string(&mut self, v: &str) -> &mut Self {
        self.len(v.len() + 1);
        self.buf.extend_from_slice(v.as_bytes());
        self.buf.push(0);
        self
    }

    /// Bytes as they are (a fixed `uint8` array, or a `uint8[]`'s body after [`Self::len`]).
    pub fn raw(&mut self, v: &[u8]) -> &mut Self {
        self.buf.extend_from_slice(v);
        self
    }
}

/// Reads one message, checking every step against what is left.
#[derive(Debug)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    at: usize,
    type_name: &'static str,
}

impl<'a> CdrReader<'a> {
    /// A reader of `payload` (header included) for messages of `type_name`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] for a payload shorter than the header or not little-endian plain
    /// CDR.
    pub fn new(payload: &'a [u8], type_name: &'static str) -> Result<Self> {
        let Some((header, body)) = payload.split_first_chunk::<4>() else {
            return Err(Ros2Error::Decode {
                type_name,
                problem: format!("{} bytes, shorter than the CDR header", payload.len()),
                offset: 0,
            });
        };
        if header[..2] != HEADER_LE[..2] {
            return Err(Ros2Error::Decode {
                type_name,
                problem: format!(
                    "encapsulation {:02x}{:02x}, expected 0001 (little-endian CDR)",
                    header[0], header[1]
                ),
                offset: 0,
            });
        }
        Ok(Self {
            body,
            at: 0,
            type_name,
        })
    }

    fn fail<T>(&self, problem: impl Into<String>) -> Result<T> {
        Err(Ros2Error::Decode {
            type_name: self.type_name,
            problem: problem.into(),
            offset: self.at,
        })
    }

    fn take(&mut self, n: usize, align: usize) -> Result<&'a [u8]> {
        let start = self.at.next_multiple_of(align);
        match self.body.get(start..start.saturating_add(n)) {
            Some(s) => {
                self.at = start + n;
                Ok(s)
            }
            None => self.fail(format!(
                "needs {n} more bytes, {} left",
                self.body.len().saturating_sub(start)
            )),
        }
    }

    fn array<const N: usize>(&mut self, align: usize) -> Result<[u8; N]> {
        let s = self.take(N, align)?;
        let mut out = [0u8; N];
        out.copy_from_slice(s);
        Ok(out)
    }

    /// A `bool` (any byte other than 0 or 1 is an error).
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end, or for a byte that is not a bool.
    pub fn bool(&mut self) -> Result<bool> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => self.fail(format!("bool byte {b}")),
        }
    }

    /// A `uint8`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1, 1)?[0])
    }

    /// An `int8`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn i8(&mut self) -> Result<i8> {
        Ok(i8::from_le_bytes(self.array::<1>(1)?))
    }

    /// A `uint32`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array(4)?))
    }

    /// An `int32`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(self.array(4)?))
    }

    /// A `float32`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn f32(&mut self) -> Result<f32> {
        Ok(f32::from_le_bytes(self.array(4)?))
    }

    /// A `float64`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.array(8)?))
    }

    /// An `int64`.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn i64(&mut self) -> Result<i64> {
        Ok(i64::from_le_bytes(self.array(8)?))
    }

    /// A sequence's length, checked against the bytes left for elements at least
    /// `min_element_bytes` long (so a hostile count cannot ask for a huge allocation).
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end, or for a count the payload cannot hold.
    pub fn len(&mut self, min_element_bytes: usize) -> Result<usize> {
        let n = self.u32()? as usize;
        let left = self.body.len().saturating_sub(self.at);
        if n.saturating_mul(min_element_bytes.max(1)) > left && min_element_bytes > 0 {
            return self.fail(format!("a sequence of {n} elements in {left} bytes"));
        }
        Ok(n)
    }

    /// A `string` (UTF-8, NUL-terminated).
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end, without its NUL, or not UTF-8.
    pub fn string(&mut self) -> Result<String> {
        let n = self.len(1)?;
        if n == 0 {
            return Ok(String::new());
        }
        let s = self.take(n, 1)?;
        let Some((0, text)) = s.split_last() else {
            return self.fail("a string without its closing NUL");
        };
        match std::str::from_utf8(text) {
            Ok(t) => Ok(t.to_owned()),
            Err(e) => self.fail(format!("a string that is not UTF-8 ({e})")),
        }
    }

    /// `n` bytes as they are.
    ///
    /// # Errors
    /// [`Ros2Error::Decode`] past the end.
    pub fn raw(&mut self, n: usize) -> Result<&'a [u8]> {
        self.take(n, 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_align_to_their_size_after_the_header() {
        let mut w = CdrWriter::default();
        w.begin().u8(7).f64(1.5).bool(true).u32(3).string("ab");
        let b = w.bytes();
        assert_eq!(&b[..4], &HEADER_LE);
        assert_eq!(b[4], 7);
        assert_eq!(&b[5..12], &[0; 7], "padding to 8 after the header");
        assert_eq!(&b[12..20], &1.5f64.to_le_bytes());
        assert_eq!(b[20], 1);
        assert_eq!(&b[24..28], &3u32.to_le_bytes());
        assert_eq!(&b[28..32], &3u32.to_le_bytes(), "length counts the NUL");
        assert_eq!(&b[32..35], b"ab\0");
        let mut r = CdrReader::new(b, "test").unwrap();
        assert_eq!(r.u8().unwrap(), 7);
        assert_eq!(r.f64().unwrap(), 1.5);
        assert!(r.bool().unwrap());
        assert_eq!(r.u32().unwrap(), 3);
        assert_eq!(r.string().unwrap(), "ab");
    }

    #[test]
    fn truncated_and_hostile_payloads_are_errors() {
        assert!(CdrReader::new(&[0, 1], "t").is_err());
        assert!(CdrReader::new(&[0, 0, 0, 0, 1], "t").is_err(), "big endian");
        let mut r = CdrReader::new(&[0, 1, 0, 0, 1, 2], "t").unwrap();
        let e = r.f64().unwrap_err();
        assert!(e.to_string().contains("needs 8 more bytes"), "{e}");
        // A count of 2^32 − 1 elements in a few bytes.
        let mut r = CdrReader::new(&[0, 1, 0, 0, 255, 255, 255, 255, 0], "t").unwrap();
        assert!(r.len(4).is_err());
        // A string without its NUL, and one that is not UTF-8.
        let mut r = CdrReader::new(&[0, 1, 0, 0, 2, 0, 0, 0, b'a', b'b'], "t").unwrap();
        assert!(r.string().is_err());
        let mut r = CdrReader::new(&[0, 1, 0, 0, 2, 0, 0, 0, 0xff, 0], "t").unwrap();
        assert!(r.string().is_err());
        let mut r = CdrReader::new(&[0, 1, 0, 0, 2], "t").unwrap();
        assert!(r.bool().is_err());
    }
}
