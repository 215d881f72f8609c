//! The manifest of a shard (`_pardyn/shard=K.toml` in the output folder):
//! what the shard computes, and which of its segments are complete, with
//! the SHA-256 of every file each wrote. A rerun trusts a segment only if
//! its files still hash to what the manifest says; `pardyn merge` trusts a
//! shard only if every segment is there and verified. The folder name
//! starts with `_` so that dataset readers (pyarrow, Spark) skip it.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::io::sha256_hex;
use crate::workload::Workload;

fn yes() -> bool {
    true
}

/// Format version of the manifest file.
pub const MANIFEST_FORMAT: u32 = 1;

/// A manifest problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ManifestError {
    /// Reading or writing failed.
    #[error("{}: {action}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done.
        action: &'static str,
        /// What the system said.
        error: std::io::Error,
    },
    /// The file is not a manifest.
    #[error("{}: not a pardyn shard manifest: {detail}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
}

/// One file a segment wrote, relative to the output folder.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileRecord {
    /// Path relative to the output folder, `/`-separated.
    pub path: String,
    /// SHA-256 of its bytes, lower-case hex.
    pub sha256: String,
}

/// A completed segment.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SegmentRecord {
    /// Segment index within the shard.
    pub segment: u64,
    /// Its files, one per table, in table order.
    pub files: Vec<FileRecord>,
}

/// A shard's manifest.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: u32,
    /// The pardyn that wrote it.
    pub pardyn_version: String,
    /// The workload file (absolute when it could be resolved).
    pub workload: String,
    /// SHA-256 of the workload file.
    pub workload_sha256: String,
    /// SHA-256 of the robot file.
    pub robot_sha256: String,
    /// K.
    pub shard: u64,
    /// N.
    pub shards: u64,
    /// The shard's global stripes, `[first, end)`.
    pub stripes: [u64; 2],
    /// Stripes per segment.
    pub segment_stripes: u64,
    /// Segments in the shard.
    pub segments: u64,
    /// Tables written per segment, in order (`envelopes` first).
    pub tables: Vec<String>,
    /// The merge runs the workload's simulations, as the unsharded run
    /// would (not after `--envelopes-only`).
    #[serde(default = "yes")]
    pub simulations: bool,
    /// Completed segments, in the order they completed.
    #[serde(default)]
    pub done: Vec<SegmentRecord>,
}

impl Manifest {
    /// What a shard of `workload` is to compute, nothing done yet.
    pub fn describe(workload: &Workload) -> Self {
        let path = std::fs::canonicalize(&workload.path).unwrap_or_else(|_| workload.path.clone());
        Self {
            format: MANIFEST_FORMAT,
            pardyn_version: env!("CARGO_PKG_VERSION").to_string(),
            workload: path.display().to_string(),
            workload_sha256: sha256_hex(workload.text.as_bytes()),
            robot_sha256: sha256_hex(workload.robot_text.as_bytes()),
            shard: 0,
            shards: 1,
            stripes: [0, 0],
            segment_stripes: 1,
            segments: 0,
            tables: Vec::new(),
            simulations: true,
            done: Vec::new(),
        }
    }

    /// Whether `other` describes the same work (its progress aside).
    pub fn same_work(&self, other: &Manifest) -> bool {
        fn key(m: &Manifest) -> impl PartialEq + '_ {
            (
                m.format,
                &m.workload_sha256,
                &m.robot_sha256,
                m.shard,
                m.shards,
                m.stripes,
                m.segment_stripes,
                &m.tables,
            )
        }
        key(self) == key(other)
    }

    /// Reads a manifest; `None` if there is no file.
    pub fn load(path: &Path) -> Result<Option<Self>, ManifestError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(error) => {
                return Err(ManifestError::Io {
                    path: path.to_path_buf(),
                    action: "cannot read",
                    error,
                })
            }
        };
        toml::from_str(&text)
            .map(Some)
            .map_err(|e| ManifestError::Malformed {
                path: path.to_path_buf(),
                detail: e.message().to_string(),
            })
    }

    /// Writes the manifest atomically: a synced temporary renamed into place.
    pub fn save(&self, path: &Path) -> Result<(), ManifestError> {
        let io = |action, error| ManifestError::Io {
            path: path.to_path_buf(),
            action,
            error,
        };
        let text = toml::to_string(self).map_err(|e| ManifestError::Malformed {
            path: path.to_path_buf(),
            detail: e.to_string(),
        })?;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| io("cannot create its folder", e))?;
        }
        let tmp = path.with_extension(format!("toml.tmp-{}", std::process::id()));
        let written = std::fs::File::create(&tmp).and_then(|mut f| {
            f.write_all(text.as_bytes())?;
            f.sync_all()
        });
        if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io("cannot write", e));
        }
        Ok(())
    }

    /// Whether every segment is done.
    pub fn complete(&self) -> bool {
        let mut seen: Vec<u64> = self.done.iter().map(|s| s.segment).collect();
        seen.sort_unstable();
        seen.dedup();
        seen.len() as u64 == self.segments && seen.iter().all(|&s| s < self.segments)
    }
}

/// Where a sharded run puts its files.
#[derive(Clone, Debug)]
pub struct Layout {
    /// The output folder.
    pub root: PathBuf,
}

impl Layout {
    /// The manifest of shard `k`.
    pub fn manifest(&self, k: u64) -> PathBuf {
        self.root.join("_pardyn").join(format!("shard={k}.toml"))
    }

    /// The folder holding every shard's manifest.
    pub fn manifests(&self) -> PathBuf {
        self.root.join("_pardyn")
    }

    /// Path, relative to the root, of a segment's part of `table`: a Hive
    /// partition `table/shard=K/` that readers see as one dataset.
    pub fn part(table: &str, shard: u64, segment: u64) -> String {
        format!("{table}/shard={shard}/part-{segment:06}.parquet")
    }

    /// The absolute path of a relative one.
    pub fn resolve(&self, relative: &str) -> PathBuf {
        self.root.join(relative)
    }
}

/// SHA-256 of a file's bytes, read in blocks.
pub fn file_sha256(path: &Path) -> Result<String, std::io::Error> {
    use sha2::{Digest, Sha256};
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// Whether every file of a segment is there with its recorded hash.
pub fn verified(layout: &Layout, segment: &SegmentRecord) -> bool {
    segment
        .files
        .iter()
        .all(|f| file_sha256(&layout.resolve(&f.path)).is_ok_and(|h| h == f.sha256))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest() -> Manifest {
        Manifest {
            format: MANIFEST_FORMAT,
            pardyn_version: "0".into(),
            workload: "/w.toml".into(),
            workload_sha256: "a".into(),
            robot_sha256: "b".into(),
            shard: 1,
            shards: 2,
            stripes: [3, 6],
            segment_stripes: 2,
            segments: 2,
            tables: vec!["envelopes".into()],
            simulations: true,
            done: vec![SegmentRecord {
                segment: 1,
                files: vec![FileRecord {
                    path: Layout::part("envelopes", 1, 1),
                    sha256: "c".into(),
                }],
            }],
        }
    }

    #[test]
    fn a_manifest_round_trips_and_knows_when_it_is_complete() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("_pardyn/shard=1.toml");
        let mut m = manifest();
        m.save(&path).expect("save");
        assert_eq!(Manifest::load(&path).expect("load"), Some(m.clone()));
        assert!(!m.complete());
        m.done.push(SegmentRecord {
            segment: 0,
            files: Vec::new(),
        });
        assert!(m.complete());
        assert!(Manifest::load(&dir.path().join("none.toml"))
            .expect("load")
            .is_none());
        std::fs::write(&path, "format = 'x'").expect("write");
        assert!(matches!(
            Manifest::load(&path),
            Err(ManifestError::Malformed { .. })
        ));
    }

    #[test]
    fn a_segment_is_verified_only_with_its_bytes() {
        let dir = tempfile::tempdir().expect("tempdir");
        let layout = Layout {
            root: dir.path().to_path_buf(),
        };
        let path = layout.resolve("t/part.parquet");
        std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
        std::fs::write(&path, b"abc").expect("write");
        let mut segment = SegmentRecord {
            segment: 0,
            files: vec![FileRecord {
                path: "t/part.parquet".into(),
                // SHA-256 of "abc" (FIPS 180-2, appendix B.1).
                sha256: "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad".into(),
            }],
        };
        assert!(verified(&layout, &segment));
        std::fs::write(&path, b"abd").expect("write");
        assert!(!verified(&layout, &segment));
        segment.files[0].path = "t/missing.parquet".into();
        assert!(!verified(&layout, &segment));
    }
}
