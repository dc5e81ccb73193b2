//! The serialized form of a snapshot: magic (8 bytes, the model's), format version (u32),
//! the GUID (38 bytes), the payload length (u64), the payload (bincode of the snapshot:
//! parameters and dynamic state, no tables the model rebuilds) and the CRC-32 of everything
//! before it; all integers little-endian. A state of another model, version or description,
//! a cut or altered one is refused by name before its payload is decoded.

use super::Snapshot;
use crate::model::Model;
use bincode::Options;

/// Bytes of a GUID in braces, as the build helper writes it.
const GUID_LEN: usize = 38;
/// Bytes before the payload: magic, format version, GUID, payload length.
const STATE_HEAD: usize = 8 + 4 + GUID_LEN + 8;

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320) of `bytes`: detects every single-bit
/// and every burst error up to 32 bits in a serialized state.
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };
    let mut c = !0u32;
    for &b in bytes {
        c = TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

/// The model's GUID as the fixed-size field of a serialized state (padded or cut to 38 bytes).
fn guid_bytes<M: Model>() -> [u8; GUID_LEN] {
    let mut g = [b' '; GUID_LEN];
    for (d, b) in g.iter_mut().zip(M::GUID.as_bytes()) {
        *d = *b;
    }
    g
}

impl<M: Model> Snapshot<M> {
    /// Size of the serialized form, counted without writing it.
    pub fn serialized_size(&self) -> usize {
        let payload = bincode::serialized_size(self).expect("snapshot serializes") as usize;
        STATE_HEAD + payload + 4
    }

    /// The serialized form (see the module's documentation).
    pub fn serialize(&self) -> Vec<u8> {
        let payload = bincode::serialize(self).expect("snapshot serializes");
        let mut out = Vec::with_capacity(STATE_HEAD + payload.len() + 4);
        out.extend_from_slice(&M::STATE_MAGIC);
        out.extend_from_slice(&M::STATE_FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&guid_bytes::<M>());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        let crc = crc32(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Reads a state written by `serialize` of this model: layout, version, GUID and
    /// checksum first, then every field (`check`). The error says why the bytes are refused.
    pub fn deserialize(bytes: &[u8]) -> Result<Self, String> {
        if bytes.len() < STATE_HEAD + 4 || bytes[..8] != M::STATE_MAGIC {
            return Err(format!(
                "the {} bytes are not a serialized {} FMU state",
                bytes.len(),
                M::NAME
            ));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != M::STATE_FORMAT_VERSION {
            return Err(format!(
                "state format version {version}, this build reads version {}",
                M::STATE_FORMAT_VERSION
            ));
        }
        if bytes[12..50] != guid_bytes::<M>() {
            return Err(format!(
                "the state belongs to another model description (GUID {}, this binary {})",
                String::from_utf8_lossy(&bytes[12..50]),
                M::GUID
            ));
        }
        let len = u64::from_le_bytes(bytes[50..58].try_into().expect("8 bytes"));
        if len != (bytes.len() - STATE_HEAD - 4) as u64 {
            return Err(format!(
                "payload length {len} does not match the {} bytes given",
                bytes.len()
            ));
        }
        let body = bytes.len() - 4;
        let stored = u32::from_le_bytes(bytes[body..].try_into().expect("4 bytes"));
        let crc = crc32(&bytes[..body]);
        if stored != crc {
            return Err(format!(
                "checksum mismatch (CRC-32 {crc:08x}, stored {stored:08x}): the bytes were altered"
            ));
        }
        let payload = &bytes[STATE_HEAD..body];
        // The options of `bincode::serialize`, reading the payload to its last byte: what
        // follows the decoded snapshot is not part of any state this build writes.
        let mut reader = payload;
        let mut snap: Self = bincode::DefaultOptions::new()
            .with_fixint_encoding()
            .allow_trailing_bytes()
            .deserialize_from(&mut reader)
            .map_err(|e| format!("payload does not decode: {e}"))?;
        if !reader.is_empty() {
            return Err(format!(
                "{} bytes after the end of the payload ({} bytes decoded): the state was extended",
                reader.len(),
                payload.len() - reader.len()
            ));
        }
        snap.check()?;
        Ok(snap)
    }
}
