//! A minimal ZIP writer: files *stored* (no compression), no ZIP64.
//!
//! Enough to bundle animation frames into one download (PNG is compressed
//! already; OBJ frames compress well, but a dependency-free writer that
//! builds everywhere, wasm32 included, matters more here). The layout is
//! PKWARE's APPNOTE 6.3: for each file a local header and the bytes, then
//! the central directory and its end record. Names are UTF-8 (flag bit 11);
//! every file is dated 1980-01-01 00:00 so the output is reproducible.

use crate::Error;

/// The most files in one archive (the limit without ZIP64).
pub const MAX_ZIP_FILES: usize = 0xFFFF;

/// The largest archive (offsets and sizes are 32-bit without ZIP64).
pub const MAX_ZIP_BYTES: u64 = 0xFFFF_FFFF;

/// The CRC-32 table (IEEE 802.3 polynomial, reflected), built at compile time.
const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

/// The CRC-32 of `bytes`, as ZIP and PNG use it.
pub fn crc32(bytes: &[u8]) -> u32 {
    !bytes.iter().fold(!0u32, |c, &b| CRC_TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8))
}

/// What the central directory needs to know of a file.
#[derive(Debug)]
struct Entry {
    name: String,
    crc: u32,
    size: u32,
    offset: u32,
}

/// A ZIP archive built in memory, one file at a time.
#[derive(Debug, Default)]
pub struct ZipWriter {
    bytes: Vec<u8>,
    entries: Vec<Entry>,
}

/// 1980-01-01 in MS-DOS date format (day 1, month 1, year 0 = 1980).
const DOS_DATE: u16 = (1 << 5) | 1;
/// Version 2.0: what a reader needs (folders, stored files).
const VERSION: u16 = 20;
/// General purpose flag bit 11: the name is UTF-8.
const UTF8_NAMES: u16 = 1 << 11;

fn put16(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn too_large(what: &'static str, count: usize, limit: usize) -> Error {
    Error::TooLarge { what, count, limit }
}

impl ZipWriter {
    /// An empty archive.
    pub fn new() -> Self {
        Self::default()
    }

    /// How many files were added.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether no file was added.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Adds a file named `name` (a relative path with `/` separators).
    ///
    /// # Errors
    /// [`Error::BadOption`] for an empty, absolute or too long name;
    /// [`Error::TooLarge`] beyond [`MAX_ZIP_FILES`] files or
    /// [`MAX_ZIP_BYTES`] bytes.
    pub fn add_file(&mut self, name: &str, contents: &[u8]) -> Result<(), Error> {
        if name.is_empty() || name.starts_with('/') || name.contains('\\') || name.len() > usize::from(u16::MAX) {
            return Err(Error::BadOption { option: "file name", message: format!("{name:?} cannot name a ZIP entry") });
        }
        if self.entries.len() >= MAX_ZIP_FILES {
            return Err(too_large("files in a ZIP archive", self.entries.len() + 1, MAX_ZIP_FILES));
        }
        // Room for this file and the directory entries of all files.
        let projected = self.bytes.len() as u64
            + 30
            + 2 * name.len() as u64
            + contents.len() as u64
            + 46 * (self.entries.len() as u64 + 1)
            + self.entries.iter().map(|e| e.name.len() as u64).sum::<u64>()
            + 22;
        if projected > MAX_ZIP_BYTES {
            return Err(too_large("bytes in a ZIP archive", projected as usize, MAX_ZIP_BYTES as usize));
        }
        let entry = Entry {
            name: name.to_string(),
            crc: crc32(contents),
            size: contents.len() as u32,
            offset: self.bytes.len() as u32,
        };
        let out = &mut self.bytes;
        put32(out, 0x0403_4b50);
        put16(out, VERSION);
        put16(out, UTF8_NAMES);
        put16(out, 0); // stored
        put16(out, 0); // 00:00
        put16(out, DOS_DATE);
        put32(out, entry.crc);
        put32(out, entry.size); // compressed = uncompressed
        put32(out, entry.size);
        put16(out, name.len() as u16);
        put16(out, 0); // no extra field
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(contents);
        self.entries.push(entry);
        Ok(())
    }

    /// Writes the central directory and returns the archive.
    pub fn finish(self) -> Vec<u8> {
        let Self { mut bytes, entries } = self;
        let directory_start = bytes.len() as u32;
        for e in &entries {
            let out = &mut bytes;
            put32(out, 0x0201_4b50);
            put16(out, VERSION); // made by: MS-DOS attributes, version 2.0
            put16(out, VERSION);
            put16(out, UTF8_NAMES);
            put16(out, 0);
            put16(out, 0);
            put16(out, DOS_DATE);
            put32(out, e.crc);
            put32(out, e.size);
            put32(out, e.size);
            put16(out, e.name.len() as u16);
            put16(out, 0); // extra
            put16(out, 0); // comment
            put16(out, 0); // disk
            put16(out, 0); // internal attributes
            put32(out, 0); // external attributes
            put32(out, e.offset);
            out.extend_from_slice(e.name.as_bytes());
        }
        let directory_size = bytes.len() as u32 - directory_start;
        put32(&mut bytes, 0x0605_4b50);
        put16(&mut bytes, 0);
        put16(&mut bytes, 0);
        put16(&mut bytes, entries.len() as u16);
        put16(&mut bytes, entries.len() as u16);
        put32(&mut bytes, directory_size);
        put32(&mut bytes, directory_start);
        put16(&mut bytes, 0);
        bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn u16_at(b: &[u8], at: usize) -> usize {
        usize::from(u16::from_le_bytes([b[at], b[at + 1]]))
    }

    fn u32_at(b: &[u8], at: usize) -> usize {
        u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]) as usize
    }

    /// Reads a stored archive back through its central directory (as
    /// readers do): (name, contents) per file, checking every CRC.
    fn read_back(zip: &[u8]) -> Vec<(String, Vec<u8>)> {
        let end = zip.len() - 22;
        assert_eq!(u32_at(zip, end), 0x0605_4b50);
        let (count, mut at) = (u16_at(zip, end + 10), u32_at(zip, end + 16));
        let mut files = Vec::new();
        for _ in 0..count {
            assert_eq!(u32_at(zip, at), 0x0201_4b50);
            let (size, name_len, offset) = (u32_at(zip, at + 24), u16_at(zip, at + 28), u32_at(zip, at + 42));
            let name = String::from_utf8(zip[at + 46..at + 46 + name_len].to_vec()).unwrap();
            assert_eq!(u32_at(zip, offset), 0x0403_4b50);
            let data_at = offset + 30 + u16_at(zip, offset + 26) + u16_at(zip, offset + 28);
            let data = zip[data_at..data_at + size].to_vec();
            assert_eq!(crc32(&data), u32_at(zip, at + 16) as u32, "{name}");
            files.push((name, data));
            at += 46 + name_len;
        }
        files
    }

    #[test]
    fn crc_check_value() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn files_read_back() {
        let mut zip = ZipWriter::new();
        zip.add_file("frames/frame_0000.obj", b"v 0 0 0\n").unwrap();
        zip.add_file("frames/\u{e9}t\u{e9}.txt", &[]).unwrap();
        zip.add_file("big.bin", &vec![7u8; 100_000]).unwrap();
        assert_eq!(zip.len(), 3);
        let files = read_back(&zip.finish());
        assert_eq!(files.len(), 3);
        assert_eq!(files[0], ("frames/frame_0000.obj".to_string(), b"v 0 0 0\n".to_vec()));
        assert_eq!(files[1].0, "frames/\u{e9}t\u{e9}.txt");
        assert_eq!(files[2].1.len(), 100_000);
        assert_eq!(read_back(&ZipWriter::new().finish()).len(), 0);
    }

    #[test]
    fn bad_names_are_refused() {
        let mut zip = ZipWriter::new();
        assert!(zip.add_file("", b"x").is_err());
        assert!(zip.add_file("/etc/passwd", b"x").is_err());
        assert!(zip.add_file("a\\b", b"x").is_err());
        assert!(zip.is_empty());
    }
}
