//! Stage keys: blake3 of the stage name, its code version, the canonical part of the scene
//! it reads, and the keys of its inputs. Equal keys mean equal outputs.

use serde::Serialize;

/// A 32-byte blake3 stage key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StageKey([u8; 32]);

impl StageKey {
    pub fn builder(stage: &str, version: u32) -> KeyBuilder {
        let mut hasher = blake3::Hasher::new();
        hasher.update(b"percolate-stage\0");
        let mut builder = KeyBuilder { hasher };
        builder = builder.text(stage);
        builder.hasher.update(&version.to_le_bytes());
        builder
    }

    pub fn hex(&self) -> String {
        blake3::Hash::from_bytes(self.0).to_hex().to_string()
    }

    /// First 12 hex digits, for terminal output.
    pub fn short(&self) -> String {
        self.hex()[..12].to_string()
    }
}

/// Accumulates the inputs of a key; every part is length-prefixed so that
/// concatenations cannot collide.
pub struct KeyBuilder {
    hasher: blake3::Hasher,
}

impl KeyBuilder {
    pub fn text(mut self, text: &str) -> Self {
        self.hasher.update(&(text.len() as u64).to_le_bytes());
        self.hasher.update(text.as_bytes());
        self
    }

    /// Canonical JSON of a serialisable part of the scene (serde field order is fixed,
    /// floats are written as shortest round-trip decimals).
    pub fn value<T: Serialize + ?Sized>(self, label: &str, value: &T) -> Self {
        let json = serde_json::to_string(value).expect("scene parts serialise");
        self.text(label).text(&json)
    }

    pub fn input(mut self, key: &StageKey) -> Self {
        self.hasher.update(b"input");
        self.hasher.update(&key.0);
        self
    }

    pub fn finish(self) -> StageKey {
        StageKey(*self.hasher.finalize().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_part_changes_the_key() {
        let base = StageKey::builder("collision", 1)
            .value("v", &[1.0, 2.0])
            .finish();
        assert_eq!(
            base,
            StageKey::builder("collision", 1)
                .value("v", &[1.0, 2.0])
                .finish()
        );
        assert_ne!(
            base,
            StageKey::builder("collision", 2)
                .value("v", &[1.0, 2.0])
                .finish()
        );
        assert_ne!(
            base,
            StageKey::builder("collisio", 1)
                .value("v", &[1.0, 2.0])
                .finish()
        );
        assert_ne!(
            base,
            StageKey::builder("collision", 1)
                .value("v", &[1.0, 2.5])
                .finish()
        );
        assert_ne!(
            base,
            StageKey::builder("collision", 1)
                .value("v", &[1.0, 2.0])
                .input(&base)
                .finish()
        );
        // Length prefixes: moving a boundary between parts changes the key.
        assert_ne!(
            StageKey::builder("s", 1).text("ab").text("c").finish(),
            StageKey::builder("s", 1).text("a").text("bc").finish()
        );
    }
}
