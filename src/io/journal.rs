//! The run journal: an append-only file of framed, checksummed records (a header record first), written
//! one `write` per record and synced at most about once a second, whose torn last record after a crash
//! is detected and dropped, never misread. Knows nothing of what the records hold.
//!
//! File layout: the 8-byte magic `DPBJRNL1`, then records. A record is its payload length (u32, little
//! endian), the CRC-32 of the length bytes and the payload (u32, little endian), then the payload. The
//! first record is the header (what the caller needs to decide whether the journal belongs to its run).

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const MAGIC: &[u8; 8] = b"DPBJRNL1";
/// Largest payload accepted when reading (a longer length field is a torn or foreign record).
const MAX_RECORD: u32 = 1 << 30;
/// Minimum time between two syncs while appending.
pub const SYNC_INTERVAL: Duration = Duration::from_secs(1);

/// A journal that could not be read or written; the message names the file.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// Creating, opening, reading, truncating, writing or syncing the file failed (or it is not a
    /// regular file).
    #[error("journal {}: {source}", path.display())]
    Io {
        /// The journal file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the magic `DPBJRNL1`, or has no intact header record after it.
    #[error("journal {}: not a dpbench journal (bad magic or header)", path.display())]
    NotAJournal {
        /// The file read.
        path: PathBuf,
    },
}

/// What [`read_journal`] found: the header, the intact records in file order, and how much of the
/// file is intact (`torn` when bytes after the last intact record were dropped).
#[derive(Debug, Clone, PartialEq)]
pub struct JournalContents {
    /// The header record's payload.
    pub header: Vec<u8>,
    /// The payloads of the intact records after the header, in file order.
    pub records: Vec<Vec<u8>>,
    /// Length (bytes) of the intact prefix of the file: magic, header and `records`, where appending
    /// continues ([`JournalWriter::append_to`]).
    pub valid_len: u64,
    /// Whether bytes after the intact prefix (a torn or corrupt record) were dropped.
    pub torn: bool,
}

/// Appends records to a journal file.
#[derive(Debug)]
pub struct JournalWriter {
    path: PathBuf,
    file: File,
    last_sync: Instant,
    dirty: bool,
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of `parts` in order.
fn crc32(parts: &[&[u8]]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };
    let mut c = !0u32;
    for p in parts {
        for &b in *p {
            c = TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
        }
    }
    !c
}

fn frame(payload: &[u8]) -> Vec<u8> {
    let len = (payload.len() as u32).to_le_bytes();
    let mut buf = Vec::with_capacity(8 + payload.len());
    buf.extend_from_slice(&len);
    buf.extend_from_slice(&crc32(&[&len, payload]).to_le_bytes());
    buf.extend_from_slice(payload);
    buf
}

impl JournalWriter {
    /// Start a new journal at `path` (replacing any file there) with `header` as its first record,
    /// synced before returning.
    pub fn create(path: &Path, header: &[u8]) -> Result<Self, JournalError> {
        let io = |source| JournalError::Io { path: path.to_path_buf(), source };
        if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let mut file = File::create(path).map_err(io)?;
        let mut buf = MAGIC.to_vec();
        buf.extend(frame(header));
        file.write_all(&buf).map_err(io)?;
        file.sync_all().map_err(io)?;
        Ok(JournalWriter { path: path.to_path_buf(), file, last_sync: Instant::now(), dirty: false })
    }

    /// Continue the journal at `path` whose intact part is `valid_len` bytes long (from
    /// [`read_journal`]): a torn tail is cut off, new records follow the last intact one.
    pub fn append_to(path: &Path, valid_len: u64) -> Result<Self, JournalError> {
        let io = |source| JournalError::Io { path: path.to_path_buf(), source };
        let mut file = OpenOptions::new().write(true).open(path).map_err(io)?;
        file.set_len(valid_len).map_err(io)?;
        file.seek(SeekFrom::End(0)).map_err(io)?;
        file.sync_all().map_err(io)?;
        Ok(JournalWriter { path: path.to_path_buf(), file, last_sync: Instant::now(), dirty: false })
    }

    /// Append one record with a single `write`; sync if the last sync is [`SYNC_INTERVAL`] ago.
    pub fn append(&mut self, payload: &[u8]) -> Result<(), JournalError> {
        let io = |source| JournalError::Io { path: self.path.clone(), source };
        self.file.write_all(&frame(payload)).map_err(io)?;
        self.dirty = true;
        if self.last_sync.elapsed() >= SYNC_INTERVAL {
            self.sync()?;
        }
        Ok(())
    }

    /// Sync what was appended to the disk.
    pub fn sync(&mut self) -> Result<(), JournalError> {
        if self.dirty {
            self.file.sync_data().map_err(|source| JournalError::Io { path: self.path.clone(), source })?;
            self.dirty = false;
        }
        self.last_sync = Instant::now();
        Ok(())
    }
}

impl Drop for JournalWriter {
    fn drop(&mut self) {
        let _ = self.sync();
    }
}

/// Read a journal: the header and every intact record. A record cut short or failing its checksum
/// ends the journal (it and anything after it are dropped); a file without the magic or without an
/// intact header is [`JournalError::NotAJournal`].
pub fn read_journal(path: &Path) -> Result<JournalContents, JournalError> {
    let io = |source| JournalError::Io { path: path.to_path_buf(), source };
    let mut bytes = Vec::new();
    super::ensure_regular_file(path).map_err(io)?;
    File::open(path).map_err(io)?.read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(JournalError::NotAJournal { path: path.to_path_buf() });
    }
    let mut at = MAGIC.len();
    let mut payloads = Vec::new();
    while let Some((payload, next)) = next_record(&bytes, at) {
        payloads.push(payload.to_vec());
        at = next;
    }
    let torn = at < bytes.len();
    let mut records = payloads.into_iter();
    let header = records.next().ok_or_else(|| JournalError::NotAJournal { path: path.to_path_buf() })?;
    Ok(JournalContents { header, records: records.collect(), valid_len: at as u64, torn })
}

fn next_record(bytes: &[u8], at: usize) -> Option<(&[u8], usize)> {
    let head = bytes.get(at..at + 8)?;
    let len_bytes: [u8; 4] = head[..4].try_into().ok()?;
    let len = u32::from_le_bytes(len_bytes);
    if len > MAX_RECORD {
        return None;
    }
    let crc = u32::from_le_bytes(head[4..8].try_into().ok()?);
    let end = at + 8 + len as usize;
    let payload = bytes.get(at + 8..end)?;
    (crc32(&[&len_bytes, payload]) == crc).then_some((payload, end))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        assert_eq!(crc32(&[b"1234", b"56789"]), 0xCBF4_3926);
    }

    #[test]
    fn records_round_trip_and_a_torn_tail_is_dropped_then_overwritten() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("j");
        let mut w = JournalWriter::create(&p, b"head").unwrap();
        w.append(b"one").unwrap();
        w.append(&[7u8; 1000]).unwrap();
        drop(w);
        let c = read_journal(&p).unwrap();
        assert_eq!((c.header.as_slice(), c.records.len(), c.torn), (&b"head"[..], 2, false));
        assert_eq!(c.records[1], vec![7u8; 1000]);
        let full = std::fs::read(&p).unwrap();
        // every cut inside the last record drops exactly that record
        for cut in [1, 4, 8, 9, 500, 1007] {
            std::fs::write(&p, &full[..full.len() - cut]).unwrap();
            let c = read_journal(&p).unwrap();
            assert_eq!((c.records.len(), c.torn), (1, true), "cut {cut}");
            assert_eq!(c.records[0], b"one");
        }
        // a flipped byte in the payload fails the checksum
        let mut bad = full.clone();
        let n = bad.len();
        bad[n - 3] ^= 1;
        std::fs::write(&p, &bad).unwrap();
        let c = read_journal(&p).unwrap();
        assert_eq!(c.records.len(), 1);
        let mut w = JournalWriter::append_to(&p, c.valid_len).unwrap();
        w.append(b"two").unwrap();
        drop(w);
        let c = read_journal(&p).unwrap();
        assert_eq!(c.records, vec![b"one".to_vec(), b"two".to_vec()]);
        assert!(!c.torn);
        std::fs::write(&p, b"garbage!garbage").unwrap();
        assert!(matches!(read_journal(&p), Err(JournalError::NotAJournal { .. })));
    }
}
