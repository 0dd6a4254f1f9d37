//! Checkpoint files: the whole state of a simulation (a scene, or a rig with its scene) in one
//! versioned file, so that a long run can stop and go on bit for bit where it stopped.
//!
//! Layout: the magic `DEMBPMCK`, the format number, the program version, what the file holds
//! (`scene`, `mpt`), a fingerprint of the settings it was made with (a rig checks it before going
//! on), the payload's length, the payload (bincode, which keeps every f64 exactly), and a checksum
//! of the payload. A file is written beside its target and renamed over it, so an interruption
//! leaves the old or the new checkpoint, never half of one.

use crate::error::SolverError;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::Path;

const MAGIC: &[u8; 8] = b"DEMBPMCK";

/// Raised whenever the layout of the file or of a checkpointed type changes.
pub const FORMAT: u32 = 2;

/// The program that writes and reads checkpoints: serde's layout of the state may change between
/// versions, so a file is read only by the version that wrote it.
const VERSION: &str = env!("CARGO_PKG_VERSION");

/// What a checkpoint file holds besides its payload.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Header {
    pub kind: String,
    pub fingerprint: String,
}

/// FNV-1a over the payload: a truncated or damaged file is told apart from a valid one.
fn checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A fingerprint of `value` (the settings a checkpointed run was made with), to tell whether a
/// checkpoint belongs to the run that finds it.
pub fn fingerprint<T: Serialize>(value: &T) -> String {
    let bytes = bincode::serialize(value).unwrap_or_default();
    format!("{:016x}", checksum(&bytes))
}

fn put_text(out: &mut Vec<u8>, text: &str) {
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
}

/// Writes `value` as a checkpoint of `kind` made with the settings `fingerprint`.
pub fn write<T: Serialize>(path: &Path, kind: &str, fingerprint: &str, value: &T) -> Result<(), SolverError> {
    let payload = bincode::serialize(value)
        .map_err(|e| SolverError::Io(format!("{}: cannot encode the checkpoint: {e}", path.display())))?;
    let mut out = Vec::with_capacity(payload.len() + 128);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    put_text(&mut out, VERSION);
    put_text(&mut out, kind);
    put_text(&mut out, fingerprint);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&checksum(&payload).to_le_bytes());
    let partial = path.with_extension("partial");
    let io = |e: std::io::Error| SolverError::Io(format!("{}: {e}", path.display()));
    std::fs::write(&partial, &out).map_err(io)?;
    std::fs::rename(&partial, path).map_err(io)
}

/// Reads the bytes of a checkpoint in order, naming the file and what is wrong with it.
struct Reader<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], SolverError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.bad(&format!(
                "it is truncated: {} bytes end inside its {what}",
                self.bytes.len()
            )));
        };
        let bytes: &'a [u8] = self.bytes;
        self.at = end;
        Ok(&bytes[end - n..end])
    }

    fn word<const N: usize>(&mut self, what: &str) -> Result<[u8; N], SolverError> {
        let part = self.take(N, what)?;
        Ok(part.try_into().expect("take returns N bytes"))
    }

    fn text(&mut self, what: &str) -> Result<String, SolverError> {
        let n = u32::from_le_bytes(self.word(what)?) as usize;
        let part = self.take(n, what)?;
        String::from_utf8(part.to_vec()).map_err(|_| self.bad(&format!("its {what} is not text")))
    }

    fn bad(&self, why: &str) -> SolverError {
        SolverError::Io(format!(
            "{} is not a usable checkpoint: {why}",
            self.path.display()
        ))
    }
}

/// Reads a checkpoint of `kind`: its header and its value. A file that is not a checkpoint, one of
/// another format or program version, of another kind, truncated or damaged is an error that
/// says which.
pub fn read<T: DeserializeOwned>(path: &Path, kind: &str) -> Result<(Header, T), SolverError> {
    let bytes = std::fs::read(path).map_err(|e| SolverError::Io(format!("{}: {e}", path.display())))?;
    let mut r = Reader {
        path,
        bytes: &bytes,
        at: 0,
    };
    if r.take(MAGIC.len(), "start").ok() != Some(MAGIC.as_slice()) {
        return Err(r.bad("it is not a dembpm checkpoint file"));
    }
    let format = u32::from_le_bytes(r.word("format number")?);
    if format != FORMAT {
        return Err(r.bad(&format!(
            "it has format {format}; this program reads format {FORMAT}"
        )));
    }
    let version = r.text("program version")?;
    if version != VERSION {
        return Err(r.bad(&format!(
            "it was written by dembpm {version}; this is dembpm {VERSION}, which reads only its own"
        )));
    }
    let found = r.text("kind")?;
    if found != kind {
        return Err(r.bad(&format!("it holds a {found}, not a {kind}")));
    }
    let fingerprint = r.text("fingerprint")?;
    let n = u64::from_le_bytes(r.word("payload length")?) as usize;
    let payload = r.take(n, "payload")?;
    let sum = u64::from_le_bytes(r.word("checksum")?);
    if sum != checksum(payload) || r.at != bytes.len() {
        return Err(r.bad("its checksum does not match: the file was damaged"));
    }
    let value =
        bincode::deserialize(payload).map_err(|e| r.bad(&format!("its state does not decode: {e}")))?;
    Ok((
        Header {
            kind: found,
            fingerprint,
        },
        value,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("dembpm-checkpoint-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("state.ckpt")
    }

    #[test]
    fn a_value_comes_back_bit_for_bit_with_its_header() {
        let path = scratch("roundtrip");
        let value = (vec![0.1 + 0.2, f64::MIN_POSITIVE, -0.0], 7u64);
        write(&path, "scene", "settings", &value).unwrap();
        let (header, back): (Header, (Vec<f64>, u64)) = read(&path, "scene").unwrap();
        assert_eq!(header.fingerprint, "settings");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back.0), bits(&value.0));
        assert_eq!(back.1, 7);
    }

    #[test]
    fn bad_files_are_refused_with_their_cause() {
        let path = scratch("bad");
        write(&path, "scene", "", &vec![1.0f64; 100]).unwrap();
        let good = std::fs::read(&path).unwrap();
        let refused = |bytes: &[u8], kind: &str| {
            std::fs::write(&path, bytes).unwrap();
            read::<Vec<f64>>(&path, kind).unwrap_err().to_string()
        };
        assert!(refused(b"x,y\n1,2\n", "scene").contains("not a dembpm checkpoint"));
        assert!(refused(&good[..good.len() / 2], "scene").contains("truncated"));
        assert!(refused(&good, "mpt").contains("holds a scene, not a mpt"));
        let mut damaged = good.clone();
        let k = damaged.len() - 20;
        damaged[k] ^= 1;
        assert!(refused(&damaged, "scene").contains("checksum"));
        let mut other_format = good.clone();
        other_format[8] = 9;
        assert!(refused(&other_format, "scene").contains("format 9"));
        let mut other_version = good;
        other_version[16] = b'~';
        assert!(refused(&other_version, "scene").contains("written by dembpm"));
    }
}
