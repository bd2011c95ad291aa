//! Where a file's bytes are: in memory, or read on demand from an open file.

use std::borrow::Cow;
use std::fs::File;
use std::io::{Read, Seek};
use std::os::unix::fs::FileExt;

use mcap::records::{self, Record};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};

use super::error::RecordError;

/// Opcode u8 + length u64 in front of every record.
pub(super) const RECORD_HEADER_LEN: usize = 9;

pub(super) enum Source {
    Memory(Vec<u8>),
    File { file: File, len: u64 },
}

impl Source {
    pub(super) fn len(&self) -> u64 {
        match self {
            Source::Memory(bytes) => bytes.len() as u64,
            Source::File { len, .. } => *len,
        }
    }

    /// `len` bytes at `offset` (callers check the range against [`len`](Self::len) first).
    pub(super) fn read_at(&self, offset: u64, len: usize) -> std::io::Result<Cow<'_, [u8]>> {
        match self {
            Source::Memory(bytes) => {
                let range = usize::try_from(offset)
                    .ok()
                    .and_then(|start| Some(start..start.checked_add(len)?));
                range
                    .and_then(|range| bytes.get(range))
                    .map(Cow::Borrowed)
                    .ok_or_else(|| std::io::ErrorKind::UnexpectedEof.into())
            }
            Source::File { file, .. } => {
                let mut buffer = vec![0; len];
                file.read_exact_at(&mut buffer, offset)?;
                Ok(Cow::Owned(buffer))
            }
        }
    }

    /// Copies the bytes at `offset` into `out` (as many as fit and exist); returns how many.
    pub(super) fn read_into(&self, offset: u64, out: &mut [u8]) -> std::io::Result<usize> {
        let available = self.len().saturating_sub(offset);
        let n = out
            .len()
            .min(usize::try_from(available).unwrap_or(usize::MAX));
        match self {
            Source::File { file, .. } => file.read_exact_at(&mut out[..n], offset)?,
            Source::Memory(_) => out[..n].copy_from_slice(&self.read_at(offset, n)?),
        }
        Ok(n)
    }

    /// The record at `offset` (parsed, owning its data) and its end; `None` if it does not fit.
    pub(super) fn record_at(
        &self,
        offset: u64,
    ) -> Result<Option<(Record<'static>, u64)>, RecordError> {
        let Some((opcode, body_len)) = self.record_header_at(offset).map_err(RecordError::Io)?
        else {
            return Ok(None);
        };
        let body_start = offset + RECORD_HEADER_LEN as u64;
        if body_len > self.len() - body_start {
            return Ok(None);
        }
        let body = self
            .read_at(body_start, body_len as usize)
            .map_err(RecordError::Io)?;
        let record = mcap::read::parse_record(opcode, &body).map_err(RecordError::Parse)?;
        Ok(Some((record.into_owned(), body_start + body_len)))
    }

    /// (opcode, declared body length) of the record at `offset`; `None` if its header does not
    /// fit in the file.
    pub(super) fn record_header_at(&self, offset: u64) -> std::io::Result<Option<(u8, u64)>> {
        let fits = offset
            .checked_add(RECORD_HEADER_LEN as u64)
            .is_some_and(|end| end <= self.len());
        if !fits {
            return Ok(None);
        }
        let header = self.read_at(offset, RECORD_HEADER_LEN)?;
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&header[1..RECORD_HEADER_LEN]);
        Ok(Some((header[0], u64::from_le_bytes(len_bytes))))
    }

    /// Whether the record at `offset` is a chunk.
    pub(super) fn is_chunk_at(&self, offset: u64) -> bool {
        self.read_at(offset, 1)
            .is_ok_and(|op| op[0] == records::op::CHUNK)
    }

    /// The summary section through mcap's sans-io summary reader (footer, then summary).
    pub(super) fn summary(&self) -> mcap::McapResult<Option<mcap::Summary>> {
        fn drive<R: Read + Seek>(mut r: R, len: u64) -> mcap::McapResult<Option<mcap::Summary>> {
            let mut reader = SummaryReader::new_with_options(
                SummaryReaderOptions::default().with_file_size(len),
            );
            while let Some(event) = reader.next_event() {
                match event? {
                    SummaryReadEvent::ReadRequest(n) => {
                        let read = r.read(reader.insert(n))?;
                        reader.notify_read(read);
                    }
                    SummaryReadEvent::SeekRequest(to) => {
                        let pos = r.seek(to)?;
                        reader.notify_seeked(pos);
                    }
                }
            }
            Ok(reader.finish())
        }
        match self {
            Source::Memory(bytes) => drive(std::io::Cursor::new(bytes.as_slice()), self.len()),
            Source::File { file, len } => drive(file, *len),
        }
    }
}
