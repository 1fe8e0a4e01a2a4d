//! Prepared maps saved to disk: a map with one planner's preparation, in a versioned,
//! checksummed binary file (`.vpp`), loaded back without preparing again.

use crate::parts::config;
use crate::{
    CarPlanner, MatrixTargets, MergedPlanner, ObstaclePlanner, PLANNERS, PlanError, PlanResult, Planner,
    PlannerOptions, RoadsPlanner, Scene,
};
use geo::Coord;
use std::path::Path;
use viaplan_map::{Map, Query};

/// The first eight bytes of every prepared file.
pub const PREPARED_MAGIC: [u8; 8] = *b"VIAPLAN\x1a";

/// The version of the prepared-file layout this build reads and writes. Files of any other
/// version are refused with a message naming both (prepare the map again).
pub const PREPARED_VERSION: u32 = 14;

/// Header: magic (8), version (4), planner name (16, zero padded), the writing viaplan's
/// version (16, zero padded), payload length (8), payload CRC-32 (4), reserved (4).
const HEADER: usize = 60;

/// One planner's preparation, of any of the built-in kinds.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum PreparedPlanner {
    /// The obstacle-avoiding planner.
    Obstacle(Box<ObstaclePlanner>),
    /// The roads planner.
    Roads(Box<RoadsPlanner>),
    /// The merged roads and open-ground planner.
    Merged(Box<MergedPlanner>),
    /// The car-like planner.
    Car(Box<CarPlanner>),
}

impl PreparedPlanner {
    /// Prepares the planner called `name` (see [`PLANNERS`]) for `map`.
    ///
    /// # Errors
    /// [`PlanError::UnknownPlanner`] for a name not in [`PLANNERS`]; whatever preparing that
    /// planner can fail with.
    pub fn new(name: &str, map: &Map, options: &PlannerOptions) -> Result<Self, PlanError> {
        Ok(match name {
            "obstacle" => ObstaclePlanner::new(map, &options.obstacle)?.into(),
            "roads" => RoadsPlanner::new(map, &options.roads)?.into(),
            "merged" => MergedPlanner::new(map, &options.obstacle, &options.roads)?.into(),
            "car" => CarPlanner::with_options(map, &options.obstacle, options.car)?.into(),
            _ => return Err(PlanError::UnknownPlanner { name: name.to_owned(), available: PLANNERS.join(", ") }),
        })
    }

    fn get(&self) -> &dyn Planner {
        match self {
            PreparedPlanner::Obstacle(p) => p.as_ref(),
            PreparedPlanner::Roads(p) => p.as_ref(),
            PreparedPlanner::Merged(p) => p.as_ref(),
            PreparedPlanner::Car(p) => p.as_ref(),
        }
    }
}

impl Planner for PreparedPlanner {
    fn name(&self) -> &'static str {
        self.get().name()
    }
    fn plan(&self, query: &Query) -> PlanResult {
        self.get().plan(query)
    }
    fn plan_all(&self, queries: &[Query]) -> Vec<PlanResult> {
        self.get().plan_all(queries)
    }
    fn scene(&self) -> Scene<'_> {
        self.get().scene()
    }
    fn matrix_row(&self, source: Coord<f64>, targets: &MatrixTargets) -> Vec<Option<(f64, f64)>> {
        self.get().matrix_row(source, targets)
    }
    fn matrix_targets(&self, targets: &[Coord<f64>]) -> MatrixTargets {
        self.get().matrix_targets(targets)
    }
    fn matrix(&self, sources: &[Coord<f64>], targets: &[Coord<f64>]) -> Vec<Vec<Option<(f64, f64)>>> {
        self.get().matrix(sources, targets)
    }
}

macro_rules! from_planner {
    ($($t:ident => $v:ident),*) => {$(
        impl From<$t> for PreparedPlanner {
            fn from(p: $t) -> Self {
                PreparedPlanner::$v(Box::new(p))
            }
        }
    )*};
}
from_planner!(ObstaclePlanner => Obstacle, RoadsPlanner => Roads, MergedPlanner => Merged, CarPlanner => Car);

/// A map and a planner prepared for it: what `viaplan prepare` writes and `viaplan plan
/// MAP.vpp` reads. Loading gives the very planner that was saved, so every answer is the same,
/// bit for bit, as from a fresh preparation.
///
/// # File layout
/// Little-endian. A 60-byte header: the magic `VIAPLAN\x1a`, the layout version
/// ([`PREPARED_VERSION`]), the planner's name and the writing viaplan's version (16 bytes each,
/// zero padded), the payload's length (u64), the CRC-32 (u32) of the header before it and the payload, 4 reserved zero bytes; then the
/// payload, the map and the planner in bincode's fixed-width encoding.
///
/// # Examples
/// ```
/// use viaplan_map::{Map, Query};
/// use viaplan_planner::{Planner, Prepared};
///
/// let map = Map::from_json_str(r#"{"obstacles": [[[4,4],[6,4],[6,6],[4,6]]]}"#).unwrap();
/// let prepared = Prepared::new(map, "obstacle", &Default::default()).unwrap();
/// let bytes = prepared.to_bytes().unwrap();
/// let loaded = Prepared::from_bytes(&bytes).unwrap();
/// let q = Query::new([1.0, 5.0], [9.0, 5.0]);
/// assert_eq!(loaded.planner.plan(&q).length, prepared.planner.plan(&q).length);
/// // A damaged file is refused, never misread.
/// let mut bad = bytes.clone();
/// bad[100] ^= 1;
/// assert!(Prepared::from_bytes(&bad).unwrap_err().to_string().contains("damaged"));
/// ```
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The map the planner was prepared from.
    pub map: Map,
    /// The prepared planner.
    pub planner: PreparedPlanner,
}

#[derive(serde::Serialize)]
struct PayloadRef<'a> {
    map: &'a Map,
    planner: &'a PreparedPlanner,
}

/// A writer that counts and checksums what passes through it.
struct Checksummed<'a, W> {
    to: &'a mut W,
    crc: crc32fast::Hasher,
    len: u64,
}

impl<W: std::io::Write> std::io::Write for Checksummed<'_, W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.to.write(buf)?;
        self.crc.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.to.flush()
    }
}

#[derive(serde::Deserialize)]
struct Payload {
    map: Map,
    planner: PreparedPlanner,
}

/// CRC-32 of the header's first 52 bytes and the payload (given by its own CRC): any changed
/// byte is noticed.
fn checksum(head: &[u8], payload: &crc32fast::Hasher) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(&head[..52]);
    h.combine(payload);
    h.finalize()
}

/// The CRC of `bytes`, as a hasher to combine.
fn crc_of(bytes: &[u8]) -> crc32fast::Hasher {
    let mut h = crc32fast::Hasher::new();
    h.update(bytes);
    h
}

/// Files at least this big are mapped into memory rather than read: the page cache's pages are
/// used where they are, instead of being copied into fresh memory, which costs more than
/// decoding them (a quarter of Monaco's roads load).
const MAPPED_BYTES: u64 = 1 << 20;

/// Payloads at least this big are checksummed in two halves at once.
const PARALLEL_CRC_BYTES: usize = 4 << 20;

/// A prepared file's bytes: mapped, or read into memory.
enum FileBytes {
    Mapped(memmap2::Mmap),
    Read(Vec<u8>),
}

impl std::ops::Deref for FileBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            FileBytes::Mapped(m) => m,
            FileBytes::Read(v) => v,
        }
    }
}

/// Maps `file` (`len` bytes) read-only into memory.
#[allow(unsafe_code)]
fn map_file(file: &std::fs::File, len: u64) -> std::io::Result<memmap2::Mmap> {
    let len = usize::try_from(len).map_err(|_| std::io::Error::other("the file is too big for memory"))?;
    // SAFETY: the mapping is read-only, lives only while `Prepared::read` checks and decodes
    // it, and nothing in this process writes the file. Another process changing the file
    // meanwhile is what the documentation of `Prepared::read` rules out: a change before the
    // checksum is computed is caught by it, as with a read racing a writer, and a file cut short
    // while mapped ends the process (SIGBUS) instead of being refused.
    unsafe { memmap2::MmapOptions::new().len(len).populate().map(file) }
}

/// The CRC of `bytes`, in two halves at once when they are many.
fn crc_parallel(bytes: &[u8]) -> crc32fast::Hasher {
    if bytes.len() < PARALLEL_CRC_BYTES {
        return crc_of(bytes);
    }
    let (a, b) = bytes.split_at(bytes.len() / 2);
    let (mut crc, rest) = rayon::join(|| crc_of(a), || crc_of(b));
    crc.combine(&rest);
    crc
}

/// The whole file and the CRC of its payload (the bytes after the header); `None` for the CRC
/// when the file is shorter than a header.
fn read_file(path: &Path) -> std::io::Result<(FileBytes, Option<crc32fast::Hasher>)> {
    let file = std::fs::File::open(path)?;
    let len = file.metadata()?.len();
    // A file system that cannot map files is read instead.
    let bytes = match (len >= MAPPED_BYTES).then(|| map_file(&file, len)).and_then(Result::ok) {
        Some(mapped) => FileBytes::Mapped(mapped),
        None => {
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut &file, &mut bytes)?;
            FileBytes::Read(bytes)
        }
    };
    let crc = bytes.get(HEADER..).map(crc_parallel);
    Ok((bytes, crc))
}

fn padded(s: &str) -> [u8; 16] {
    let mut out = [0u8; 16];
    for (o, b) in out.iter_mut().zip(s.bytes()) {
        *o = b;
    }
    out
}

fn unpadded(b: &[u8]) -> String {
    String::from_utf8_lossy(b).trim_end_matches('\0').to_owned()
}

fn bad(problem: impl Into<String>) -> PlanError {
    PlanError::PreparedFile { path: None, problem: problem.into() }
}

impl Prepared {
    /// Prepares the planner called `name` (see [`crate::PLANNERS`]) for `map`.
    ///
    /// # Errors
    /// As [`crate::planner_by_name`].
    pub fn new(map: Map, name: &str, options: &PlannerOptions) -> Result<Self, PlanError> {
        let planner = PreparedPlanner::new(name, &map, options)?;
        Ok(Prepared { map, planner })
    }

    /// The file's bytes.
    ///
    /// # Errors
    /// [`PlanError::PreparedFile`] if the planner could not be encoded (it always can).
    pub fn to_bytes(&self) -> Result<Vec<u8>, PlanError> {
        let payload = bincode::serde::encode_to_vec(self.payload(), config())
            .map_err(|e| bad(format!("could not encode the planner: {e}")))?;
        let mut crc = crc32fast::Hasher::new();
        crc.update(&payload);
        let mut out = self.header(payload.len() as u64, &crc);
        out.extend_from_slice(&payload);
        Ok(out)
    }

    fn payload(&self) -> PayloadRef<'_> {
        PayloadRef { map: &self.map, planner: &self.planner }
    }

    /// The header before a payload of `len` bytes whose CRC so far is `payload_crc`.
    fn header(&self, len: u64, payload_crc: &crc32fast::Hasher) -> Vec<u8> {
        let mut head = Vec::with_capacity(HEADER);
        head.extend_from_slice(&PREPARED_MAGIC);
        head.extend_from_slice(&PREPARED_VERSION.to_le_bytes());
        head.extend_from_slice(&padded(self.planner.name()));
        head.extend_from_slice(&padded(env!("CARGO_PKG_VERSION")));
        head.extend_from_slice(&len.to_le_bytes());
        // The checksum of `checksum`: these 52 bytes, then the payload.
        let mut crc = crc32fast::Hasher::new();
        crc.update(&head);
        crc.combine(payload_crc);
        head.extend_from_slice(&crc.finalize().to_le_bytes());
        head.extend_from_slice(&[0; 4]);
        debug_assert_eq!(head.len(), HEADER);
        head
    }

    /// Reads a prepared file's bytes. Everything is checked before it is used: the magic, the
    /// version, the length and the checksum, then the contents as they decode.
    ///
    /// # Errors
    /// [`PlanError::PreparedFile`] naming the problem: not a prepared file, another version,
    /// truncated, damaged (checksum), or contents that do not decode.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, PlanError> {
        Self::from_bytes_with_crc(bytes, None)
    }

    /// [`Prepared::from_bytes`], given the CRC of the bytes after the header if it is known.
    fn from_bytes_with_crc(bytes: &[u8], payload_crc: Option<crc32fast::Hasher>) -> Result<Self, PlanError> {
        if bytes.len() < PREPARED_MAGIC.len() || bytes[..8] != PREPARED_MAGIC {
            let head: String = bytes.iter().take(8).map(|b| format!("{b:02x}")).collect::<Vec<_>>().join(" ");
            return Err(bad(format!(
                "not a viaplan prepared file (it starts with [{head}], a prepared file with \"VIAPLAN\"); \
                 write one with `viaplan prepare`"
            )));
        }
        if bytes.len() < HEADER {
            return Err(bad(format!("truncated: {} bytes, shorter than the {HEADER}-byte header", bytes.len())));
        }
        let u32_at = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let version = u32_at(8);
        let name = unpadded(&bytes[12..28]);
        let writer = unpadded(&bytes[28..44]);
        if version != PREPARED_VERSION {
            return Err(bad(format!(
                "prepared-file version {version} (written by viaplan {writer}), but this viaplan {} reads \
                 version {PREPARED_VERSION}; prepare the map again",
                env!("CARGO_PKG_VERSION")
            )));
        }
        let mut len8 = [0u8; 8];
        len8.copy_from_slice(&bytes[44..52]);
        let len = u64::from_le_bytes(len8);
        let have = (bytes.len() - HEADER) as u64;
        if have < len {
            return Err(bad(format!(
                "truncated: the header promises {len} bytes of {name} planner after it, the file has {have} \
                 (byte offset {} is the end)",
                bytes.len()
            )));
        }
        if have > len {
            return Err(bad(format!(
                "damaged: {} bytes past the end of the contents at byte offset {}",
                have - len,
                HEADER as u64 + len
            )));
        }
        if bytes[56..60] != [0; 4] {
            return Err(bad("damaged: the header's reserved bytes (byte offsets 56 to 59) are not zero"));
        }
        let payload = &bytes[HEADER..];
        // Nothing is decoded unless the checksum matches.
        let payload_crc = payload_crc.unwrap_or_else(|| crc_of(payload));
        let (stored, computed) = (u32_at(52), checksum(&bytes[..52], &payload_crc));
        if stored != computed {
            return Err(bad(format!(
                "damaged: the contents' checksum is {computed:08x}, the header says {stored:08x}"
            )));
        }
        let (p, used): (Payload, usize) = bincode::serde::decode_from_slice(payload, config())
            .map_err(|e| bad(format!("damaged: the {name} planner does not decode: {e}")))?;
        if used != payload.len() || p.planner.name() != name {
            return Err(bad(format!(
                "damaged: the contents end at byte offset {} of {} or hold a {} planner where the header \
                 says {name}",
                HEADER + used,
                bytes.len(),
                p.planner.name()
            )));
        }
        Ok(Prepared { map: p.map, planner: p.planner })
    }

    /// Writes the file.
    ///
    /// # Errors
    /// [`PlanError::PreparedFile`] naming the path when it cannot be written.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), PlanError> {
        use std::io::{Seek, Write};
        let path = path.as_ref();
        let cannot = |e: std::io::Error| PlanError::PreparedFile {
            path: Some(path.display().to_string()),
            problem: format!("cannot write: {e}"),
        };
        // The payload goes straight to the file, counted and checksummed on the way (no copy
        // of it in memory), after room for the header, which is written last: a file cut
        // short while writing has no magic and is refused as not a prepared file.
        let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(cannot)?);
        file.write_all(&[0; HEADER]).map_err(cannot)?;
        let mut out = Checksummed { to: &mut file, crc: crc32fast::Hasher::new(), len: 0 };
        bincode::serde::encode_into_std_write(self.payload(), &mut out, config())
            .map_err(|e| bad(format!("could not encode the planner: {e}")))?;
        let head = self.header(out.len, &out.crc);
        let mut file = file.into_inner().map_err(|e| cannot(e.into_error()))?;
        file.rewind().and_then(|()| file.write_all(&head)).and_then(|()| file.flush()).map_err(cannot)
    }

    /// Reads a file written by [`Prepared::write`]. A file of a megabyte or more is mapped
    /// into memory while it is checked and decoded (the page cache's pages are read where
    /// they are, not copied): it must not be changed or cut short meanwhile. A change is caught
    /// by the checksum as with any read racing a writer; a file cut short while mapped ends the
    /// process with SIGBUS.
    ///
    /// # Errors
    /// As [`Prepared::from_bytes`], with the path; [`PlanError::PreparedFile`] when the file
    /// cannot be read.
    pub fn read(path: impl AsRef<Path>) -> Result<Self, PlanError> {
        let path = path.as_ref();
        let named = |problem: String| PlanError::PreparedFile { path: Some(path.display().to_string()), problem };
        let (bytes, crc) = read_file(path).map_err(|e| named(format!("cannot read: {e}")))?;
        Self::from_bytes_with_crc(&bytes, crc).map_err(|e| match e {
            PlanError::PreparedFile { problem, .. } => named(problem),
            other => other,
        })
    }

    /// Whether these bytes start like a prepared file (for tools that take either a map or a
    /// prepared file).
    pub fn is_prepared(bytes: &[u8]) -> bool {
        bytes.starts_with(&PREPARED_MAGIC)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A big file, mapped and checksummed in two halves at once, is the file, and its payload's
    /// CRC is the one a single pass gives, as for a small file read at once.
    #[test]
    fn big_files_mapped_whole() -> std::io::Result<()> {
        let len = PARALLEL_CRC_BYTES + 12_345;
        let bytes: Vec<u8> = (0..len).map(|i| (i.wrapping_mul(2_654_435_761) >> 7) as u8).collect();
        let dir = std::env::temp_dir().join(format!("viaplan-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let path = dir.join("big.bin");
        std::fs::write(&path, &bytes)?;
        let (read, crc) = read_file(&path)?;
        assert!(matches!(read, FileBytes::Mapped(_)));
        assert!(*read == *bytes);
        assert_eq!(crc.map(crc32fast::Hasher::finalize), Some(crc_of(&bytes[HEADER..]).finalize()));
        // The small-file path agrees.
        std::fs::write(&path, &bytes[..1000])?;
        let (read, crc) = read_file(&path)?;
        assert!(matches!(read, FileBytes::Read(_)));
        assert_eq!(
            (&*read, crc.map(crc32fast::Hasher::finalize)),
            (&bytes[..1000], Some(crc_of(&bytes[HEADER..1000]).finalize()))
        );
        std::fs::remove_dir_all(&dir)
    }
}
