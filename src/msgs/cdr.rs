//! The one CDR decoding policy of hodyn, for every input path (replay, the live node, the
//! benchmarks): the encapsulation header says little or big endian (CDR_LE `00 01`, CDR_BE
//! `00 00`; anything else is refused), and up to [`MAX_TRAILING_PADDING`] bytes may follow
//! the message (rmw pads payloads to a multiple of 4); more is a malformed payload.
//!
//! Messages are decoded in place (`serde`'s `deserialize_in_place`): strings and vectors of the
//! target are overwritten, so decoding into a reused message allocates nothing once it has grown.

use serde::Deserialize;
use serde::de::{DeserializeSeed, Deserializer, SeqAccess, Visitor};

use super::{CDR_LE_HEADER, CdrError, RosMessage};

/// Most bytes after the end of a message that are still padding.
pub const MAX_TRAILING_PADDING: usize = 3;

/// CDR big endian encapsulation header (`CDR_BE`, options 0).
pub const CDR_BE_HEADER: [u8; 4] = [0x00, 0x00, 0x00, 0x00];

/// Decodes a CDR payload (with its encapsulation header) into `target`, reusing its
/// allocations. Never panics on malformed input; on error `target` holds unspecified values.
pub fn decode_cdr_into<T: RosMessage>(payload: &[u8], target: &mut T) -> Result<(), CdrError> {
    let type_name = T::TYPE_NAME;
    let len = payload.len();
    if len < 4 {
        return Err(CdrError::MissingHeader { type_name, len });
    }
    let body = &payload[4..];
    let decoded = match [payload[0], payload[1]] {
        [a, b] if [a, b] == CDR_LE_HEADER[0..2] => {
            decode_body::<byteorder::LittleEndian, T>(body, target)
        }
        [a, b] if [a, b] == CDR_BE_HEADER[0..2] => {
            decode_body::<byteorder::BigEndian, T>(body, target)
        }
        found => return Err(CdrError::WrongEncapsulation { type_name, found }),
    };
    let consumed = decoded.map_err(|cause| CdrError::Malformed {
        type_name,
        len,
        cause,
    })?;
    let trailing = body.len().saturating_sub(consumed);
    if trailing > MAX_TRAILING_PADDING {
        return Err(CdrError::TrailingBytes {
            type_name,
            len,
            trailing,
        });
    }
    Ok(())
}

/// The body in byte order `BO` into `target`; the number of bytes consumed.
fn decode_body<BO: byteorder::ByteOrder, T: RosMessage>(
    body: &[u8],
    target: &mut T,
) -> Result<usize, cdr_encoding::Error> {
    let mut deserializer = cdr_encoding::CdrDeserializer::<BO>::new(body);
    InPlace(target).deserialize(&mut deserializer)?;
    Ok(deserializer.bytes_consumed())
}

/// Deserializes into the target in place.
pub struct InPlace<'a, T>(pub &'a mut T);

impl<'de, T: Deserialize<'de>> DeserializeSeed<'de> for InPlace<'_, T> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        T::deserialize_in_place(deserializer, self.0)
    }
}

/// The same policy for a deserializer that has taken the encapsulation header off already
/// (a DDS reader, which picks the byte order by the header): the message in place, then at
/// most [`MAX_TRAILING_PADDING`] bytes, else an error. For CDR deserializers only (it reads
/// the rest of the body as bytes until the input ends).
pub struct InPlaceBody<'a, T>(pub &'a mut T);

impl<'de, T: RosMessage> DeserializeSeed<'de> for InPlaceBody<'_, T> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        // A CDR tuple adds nothing to the encoding: the message, then bytes one at a time.
        deserializer.deserialize_tuple(usize::MAX, BodyVisitor(self.0))
    }
}

struct BodyVisitor<'a, T>(&'a mut T);

impl<'de, T: RosMessage> Visitor<'de> for BodyVisitor<'_, T> {
    type Value = ();

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a CDR {} body", T::TYPE_NAME)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        if seq.next_element_seed(InPlace(self.0))?.is_none() {
            return Err(serde::de::Error::custom("empty body"));
        }
        let mut trailing = 0;
        // The end of the input is an error of the deserializer: it ends the count.
        while let Ok(Some(_)) = seq.next_element::<u8>() {
            trailing += 1;
            if trailing > MAX_TRAILING_PADDING {
                return Err(serde::de::Error::custom(format!(
                    "{}: more than {MAX_TRAILING_PADDING} bytes after the end of the message",
                    T::TYPE_NAME
                )));
            }
        }
        Ok(())
    }
}
