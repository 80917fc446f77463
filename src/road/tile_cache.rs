//! A disk cache of synthesised ISO 8608 tiles, so that a run on a road this machine has
//! driven before does not synthesise its tiles again (three 200 m tiles, about 70 ms,
//! stand between a comfort run's start and its first step).
//!
//! A tile is stored under a key that hashes everything its heights depend on (the
//! surface's seed, grid, spectral amplitudes, the file format, the source of the synthesis
//! and the locked dependency versions, and the FFT's instruction set), in a file that repeats the key and the tile index and ends its header with a
//! checksum of the heights: a file that does not match in every respect is ignored and the
//! tile built again, so a cached tile is the built one, bit for bit, or is not used. Files
//! are written to a temporary name and renamed into place, so concurrent runs (a sweep's
//! workers, `compare`'s threads) never read a half-written one. The directory is
//! `$VSASIM_CACHE_DIR` (empty or `off`: no cache), else `$XDG_CACHE_HOME/vsasim`, else
//! `~/.cache/vsasim`; at most [`MAX_CACHE_BYTES`] of tiles are kept, the least recently
//! written removed first. A cache that cannot be written is not an error: the tile is
//! then built as without one.
//!
//! Written by hand: the format is 40 bytes of header and the heights; no crate adds to
//! that.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Most bytes of tiles kept in the cache directory (80 tiles: 16 km of a 4 m wide road).
pub const MAX_CACHE_BYTES: u64 = 512 << 20;

/// File format version (part of every key).
const FORMAT: u64 = 1;

/// A hash of the source that synthesises the tiles and of the locked dependency versions
/// (rustfft's among them), computed at compile time and part of every key: a build whose
/// synthesis or FFT differs in any byte does not read the tiles of another.
const SOURCE_HASH: u64 = {
    const fn fnv_bytes(mut h: u64, b: &[u8]) -> u64 {
        let mut i = 0;
        while i < b.len() {
            h ^= b[i] as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
            i += 1;
        }
        h
    }
    let h = fnv_bytes(0xcbf2_9ce4_8422_2325, include_bytes!("iso8608.rs"));
    let h = fnv_bytes(h, include_bytes!("tile_cache.rs"));
    fnv_bytes(h, include_bytes!("../../Cargo.lock"))
};
const MAGIC: &[u8; 8] = b"VSATILE1";
const HEADER_BYTES: usize = 40;

/// The cache directory, from the environment (see the module docs), or `None`.
pub fn dir() -> Option<&'static Path> {
    static DIR: OnceLock<Option<PathBuf>> = OnceLock::new();
    DIR.get_or_init(|| {
        let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
        match std::env::var_os("VSASIM_CACHE_DIR") {
            Some(v) if v.is_empty() || v == "off" => None,
            Some(v) => Some(PathBuf::from(v)),
            None => env("XDG_CACHE_HOME")
                .map(PathBuf::from)
                .or_else(|| env("HOME").map(|h| PathBuf::from(h).join(".cache")))
                .map(|d| d.join("vsasim")),
        }
    })
    .as_deref()
}

/// 64-bit FNV-1a over words.
fn fnv(words: impl IntoIterator<Item = u64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        for b in w.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The key of a surface's tiles: a hash of the format, the source ([`SOURCE_HASH`]), the
/// instruction set the FFT uses, and `words` (everything the heights depend on, as the
/// caller lists them).
pub fn key(words: impl IntoIterator<Item = u64>) -> u64 {
    #[cfg(target_arch = "x86_64")]
    let isa = u64::from(std::arch::is_x86_feature_detected!("avx"))
        | u64::from(std::arch::is_x86_feature_detected!("fma")) << 1
        | u64::from(std::arch::is_x86_feature_detected!("sse4.1")) << 2;
    #[cfg(not(target_arch = "x86_64"))]
    let isa = 0u64;
    fnv([FORMAT, SOURCE_HASH, isa].into_iter().chain(words))
}

/// A checksum of the heights, a word at a time (FNV-1a's step on 64-bit words: a byte at
/// a time cost as much as reading the file).
fn checksum(data: &[f32]) -> u64 {
    data.chunks(2)
        .map(|c| u64::from(c[0].to_bits()) | u64::from(c.get(1).map_or(0, |x| x.to_bits())) << 32)
        .fold(0xcbf2_9ce4_8422_2325, |h, w| {
            (h ^ w).wrapping_mul(0x0100_0000_01b3).rotate_left(29)
        })
}

fn file(dir: &Path, key: u64, tile: i64) -> PathBuf {
    dir.join(format!("iso8608-{key:016x}-{tile}.tile"))
}

/// Tile `tile` of the surface `key`, `len` heights, if the cache holds it intact.
pub fn load(dir: &Path, key: u64, tile: i64, len: usize) -> Option<Vec<f32>> {
    let mut f = std::fs::File::open(file(dir, key, tile)).ok()?;
    let mut h = [0u8; HEADER_BYTES];
    f.read_exact(&mut h).ok()?;
    let word =
        |i: usize| u64::from_le_bytes(h[8 + 8 * i..16 + 8 * i].try_into().unwrap_or_default());
    if &h[..8] != MAGIC || word(0) != key || word(1) != tile as u64 || word(2) != len as u64 {
        return None;
    }
    // In 64 kB pieces (no second copy of the tile in memory).
    let mut data: Vec<f32> = Vec::with_capacity(len);
    let mut buf = vec![0u8; 1 << 16];
    while data.len() < len {
        let n = (4 * (len - data.len())).min(buf.len());
        f.read_exact(&mut buf[..n]).ok()?;
        data.extend(
            buf[..n]
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        );
    }
    // Nothing after the heights.
    if f.read(&mut [0u8; 1]).ok()? != 0 {
        return None;
    }
    (checksum(&data) == word(3)).then_some(data)
}

/// Store tile `tile` of surface `key` (written to a temporary file, then renamed into
/// place); then trim the directory to [`MAX_CACHE_BYTES`].
pub fn store(dir: &Path, key: u64, tile: i64, data: &[f32]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let dest = file(dir, key, tile);
    let tmp = dir.join(format!(
        ".{}.{}.{:?}.tmp",
        dest.file_name().and_then(|n| n.to_str()).unwrap_or("tile"),
        std::process::id(),
        std::thread::current().id()
    ));
    let result = (|| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        f.write_all(MAGIC)?;
        for w in [key, tile as u64, data.len() as u64, checksum(data)] {
            f.write_all(&w.to_le_bytes())?;
        }
        for x in data {
            f.write_all(&x.to_le_bytes())?;
        }
        // No fsync: a file cut short by a crash fails its checksum and is built again.
        f.into_inner().map_err(|e| e.into_error())?;
        std::fs::rename(&tmp, &dest)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result?;
    trim(dir, MAX_CACHE_BYTES);
    Ok(())
}

/// Temporary files older than this are left over from a process that ended while it wrote
/// (a run's look-ahead thread is not waited for), s.
const STALE_TMP_S: u64 = 600;

/// Remove the least recently written tiles until at most `max_bytes` remain, and
/// temporary files left over by processes that ended while writing.
fn trim(dir: &Path, max_bytes: u64) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let now = std::time::SystemTime::now();
    let mut tiles: Vec<(std::time::SystemTime, u64, PathBuf)> = Vec::new();
    for e in entries.filter_map(Result::ok) {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(modified) = e
            .metadata()
            .ok()
            .and_then(|m| Some((m.modified().ok()?, m.len())))
        else {
            continue;
        };
        if name.starts_with(".iso8608-") && name.ends_with(".tmp") {
            if now
                .duration_since(modified.0)
                .is_ok_and(|age| age.as_secs() > STALE_TMP_S)
            {
                let _ = std::fs::remove_file(e.path());
            }
        } else if name.starts_with("iso8608-") && name.ends_with(".tile") {
            tiles.push((modified.0, modified.1, e.path()));
        }
    }
    let mut total: u64 = tiles.iter().map(|t| t.1).sum();
    tiles.sort();
    for (_, len, path) in tiles {
        if total <= max_bytes {
            break;
        }
        if std::fs::remove_file(&path).is_ok() {
            total -= len;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heights(n: usize, seed: u32) -> Vec<f32> {
        (0..n)
            .map(|i| ((i as f32 + seed as f32) * 0.37).sin() * 1e-3)
            .collect()
    }

    /// A stored tile comes back bit for bit; any file that does not match the surface,
    /// the tile, its length or its checksum (a truncated, padded or flipped file) is not
    /// used.
    #[test]
    fn a_tile_comes_back_bit_for_bit_or_not_at_all() {
        let d = tempfile::tempdir().unwrap();
        let data = heights(10_001, 3);
        let k = key([7, 8, 9]);
        store(d.path(), k, -1, &data).unwrap();
        let back = load(d.path(), k, -1, data.len()).unwrap();
        assert!(
            back.iter()
                .zip(&data)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert!(load(d.path(), k, 0, data.len()).is_none(), "another tile");
        assert!(
            load(d.path(), k ^ 1, -1, data.len()).is_none(),
            "another surface"
        );
        assert!(
            load(d.path(), k, -1, data.len() - 1).is_none(),
            "another length"
        );
        let path = file(d.path(), k, -1);
        let bytes = std::fs::read(&path).unwrap();
        let mut flipped = bytes.clone();
        flipped[HEADER_BYTES + 4 * 5000] ^= 0x10;
        std::fs::write(&path, &flipped).unwrap();
        assert!(load(d.path(), k, -1, data.len()).is_none(), "a flipped bit");
        std::fs::write(&path, &bytes[..bytes.len() - 4]).unwrap();
        assert!(load(d.path(), k, -1, data.len()).is_none(), "truncated");
        let mut padded = bytes.clone();
        padded.push(0);
        std::fs::write(&path, &padded).unwrap();
        assert!(load(d.path(), k, -1, data.len()).is_none(), "padded");
        // No temporary files are left behind.
        let names: Vec<String> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    /// The directory is trimmed to its size, the oldest tiles first.
    #[test]
    fn the_cache_keeps_the_newest_tiles_within_its_size() {
        let d = tempfile::tempdir().unwrap();
        let data = heights(1000, 1);
        for t in 0..4 {
            store(d.path(), 1, t, &data).unwrap();
            // Distinct modification times.
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let one = std::fs::metadata(file(d.path(), 1, 0)).unwrap().len();
        trim(d.path(), 2 * one);
        let kept: Vec<bool> = (0..4).map(|t| file(d.path(), 1, t).exists()).collect();
        assert_eq!(kept, [false, false, true, true]);
    }
}
