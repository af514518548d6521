//! Shards of a plan (`--shard K/N`, docs/scale.md): the interleaved slicing rule, the shard manifest
//! `shard.toml` (K, N, the rule, the plan length, the fingerprint), and the coverage check of a merge.
//!
//! Shard K of N holds the plan indices `i` with `i mod N = K − 1` (in plan order). The plan lists each
//! controller's runs contiguously, so interleaving gives every shard about `1/N` of every controller's
//! runs: shards cost about the same even when one controller is 1000× slower than another (cutting the
//! plan into blocks would give one shard all of the slow controller).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::fingerprint::Fingerprint;

/// Shard `k` of `n` (1 ≤ k ≤ n).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Shard {
    /// Which shard, 1-based.
    pub k: usize,
    /// How many shards the plan is cut into.
    pub n: usize,
}

/// The slicing rule written into `shard.toml`.
pub const RULE: &str = "interleaved: plan indices i (0-based, after --only) with i mod n = k - 1";

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (k, n) = s.split_once('/').ok_or_else(|| format!("`{s}`: expected K/N, e.g. 1/4"))?;
        let parse = |v: &str, what: &str| {
            v.trim().parse::<usize>().map_err(|_| format!("`{s}`: {what} `{v}` is not a non-negative integer"))
        };
        let (k, n) = (parse(k, "K")?, parse(n, "N")?);
        if n == 0 {
            return Err(format!("`{s}`: N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(format!("`{s}`: K must be in 1..={n}"));
        }
        Ok(Shard { k, n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// The whole plan as one shard.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// The plan indices of this shard in a plan of `len` runs, ascending.
    pub fn indices(&self, len: usize) -> Vec<usize> {
        (self.k - 1..len).step_by(self.n).collect()
    }

    /// How many runs [`Shard::indices`] gives, without building them (a manifest may claim any plan size).
    pub fn count(&self, len: usize) -> usize {
        if len < self.k {
            0
        } else {
            (len - self.k) / self.n + 1
        }
    }

    /// Whether plan index `i` belongs to this shard.
    pub fn holds(&self, i: usize) -> bool {
        i % self.n == self.k - 1
    }

    /// The default output folder of the shard: `results/<scenario>/shard-K-of-N`.
    pub fn default_dir(&self, scenario: &str) -> PathBuf {
        PathBuf::from("results").join(scenario).join(format!("shard-{}-of-{}", self.k, self.n))
    }
}

/// The manifest `shard.toml` of a shard folder.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardManifest {
    /// The shard's K.
    pub k: usize,
    /// The shard's N.
    pub n: usize,
    /// The slicing rule ([`RULE`]).
    pub rule: String,
    /// Length of the whole plan after `--only` filtering.
    pub plan_len: usize,
    /// Number of runs in this shard.
    pub runs: usize,
    /// The scenario file as given on the command line (what `dpbench merge` loads for the report).
    pub scenario: String,
    /// The `--only` filters, as given (`key=value`).
    pub only: Vec<String>,
    /// The plan fingerprint; every shard of a merge must have the same.
    pub fingerprint: Fingerprint,
}

/// File name of the manifest in a shard folder.
pub const MANIFEST: &str = "shard.toml";

/// A manifest that could not be read or does not fit with the others.
#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    /// `shard.toml` is missing, unreadable or not a manifest, or its K/N or run count is impossible.
    #[error("shard {}: {problem}", dir.display())]
    Manifest {
        /// The shard folder.
        dir: PathBuf,
        /// What is wrong with its manifest.
        problem: String,
    },
    /// The shard is of another split, scenario, plan length or fingerprint than the first shard given,
    /// or its K was given twice.
    #[error("shard {}: {problem}", dir.display())]
    Mismatch {
        /// The shard folder.
        dir: PathBuf,
        /// What differs, naming the folder it differs from.
        problem: String,
    },
    /// No shard folder was given, or some K of 1..=N is missing (the message lists them).
    #[error("{0}")]
    Coverage(String),
}

impl ShardManifest {
    /// The manifest's K/N as a [`Shard`].
    pub fn shard(&self) -> Shard {
        Shard { k: self.k, n: self.n }
    }

    /// The manifest as TOML text.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(self).unwrap_or_default();
        format!(
            "# dpbench shard manifest (docs/scale.md); written last, so its presence marks a finished shard.\n{body}"
        )
    }

    /// Read `dir/shard.toml`.
    pub fn read(dir: &Path) -> Result<ShardManifest, ShardError> {
        let err = |problem: String| ShardError::Manifest { dir: dir.to_path_buf(), problem };
        let path = dir.join(MANIFEST);
        let text = crate::io::read_input_to_string(&path).map_err(|e| err(format!("cannot read {MANIFEST}: {e}")))?;
        let m: ShardManifest = toml::from_str(&text).map_err(|e| err(format!("{MANIFEST}: {}", e.message())))?;
        if m.n == 0 || m.k == 0 || m.k > m.n {
            return Err(err(format!("{MANIFEST}: shard {}/{} is not a valid K/N", m.k, m.n)));
        }
        if m.runs != m.shard().count(m.plan_len) {
            return Err(err(format!(
                "{MANIFEST}: {} runs do not fit shard {} of a {}-run plan",
                m.runs,
                m.shard(),
                m.plan_len
            )));
        }
        Ok(m)
    }
}

/// Check that `shards` (folder, manifest) are the shards 1..N of one plan, each exactly once, with
/// one fingerprint; return them ordered by K. Errors name the shard folder and what differs.
pub fn check_coverage(shards: Vec<(PathBuf, ShardManifest)>) -> Result<Vec<(PathBuf, ShardManifest)>, ShardError> {
    let Some((first_dir, first)) = shards.first().cloned() else {
        return Err(ShardError::Coverage("no shard folders given".into()));
    };
    let mut by_k: BTreeMap<usize, (PathBuf, ShardManifest)> = BTreeMap::new();
    for (dir, m) in shards {
        let mismatch = |problem: String| ShardError::Mismatch { dir: dir.clone(), problem };
        if m.n != first.n {
            return Err(mismatch(format!(
                "is shard {} but {} is shard {}: not of the same split",
                m.shard(),
                first_dir.display(),
                first.shard()
            )));
        }
        if m.plan_len != first.plan_len || m.scenario != first.scenario {
            return Err(mismatch(format!(
                "scenario {} with {} runs, but {} has scenario {} with {} runs",
                m.scenario,
                m.plan_len,
                first_dir.display(),
                first.scenario,
                first.plan_len
            )));
        }
        let changed = first.fingerprint.differences(&m.fingerprint);
        if !changed.is_empty() {
            return Err(mismatch(format!(
                "plan fingerprint differs from {}: {}",
                first_dir.display(),
                changed.join("; ")
            )));
        }
        if let Some((other, _)) = by_k.get(&m.k) {
            return Err(mismatch(format!("shard {} given twice (also {})", m.shard(), other.display())));
        }
        by_k.insert(m.k, (dir, m));
    }
    // every K is in 1..=N (checked on reading), so N − |given| are missing; name the first ten
    let absent = first.n - by_k.len();
    if absent > 0 {
        let mut missing: Vec<String> =
            (1..=first.n).filter(|k| !by_k.contains_key(k)).take(10).map(|k| format!("{k}/{}", first.n)).collect();
        if absent > missing.len() {
            missing.push(format!("and {} more", absent - missing.len()));
        }
        return Err(ShardError::Coverage(format!(
            "shard{} {} of {} missing",
            if absent > 1 { "s" } else { "" },
            missing.join(", "),
            first.scenario
        )));
    }
    Ok(by_k.into_values().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_k_of_n_and_rejects_out_of_range() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { k: 2, n: 3 }));
        for bad in ["0/3", "4/3", "1/0", "1", "a/3", "-1/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert!("4/3".parse::<Shard>().unwrap_err().contains("1..=3"));
        assert!("1/0".parse::<Shard>().unwrap_err().contains("at least 1"));
    }

    #[test]
    fn interleaved_shards_partition_the_plan_and_balance_each_block() {
        for n in 1..8 {
            let mut all: Vec<usize> = (1..=n).flat_map(|k| Shard { k, n }.indices(23)).collect();
            all.sort();
            assert_eq!(all, (0..23).collect::<Vec<_>>());
        }
        // a block of 40 slow runs (one controller) splits 10/10/10/10 over 4 shards
        let slow = 17..57;
        for k in 1..=4 {
            let s = Shard { k, n: 4 };
            assert_eq!(s.indices(100).iter().filter(|i| slow.contains(*i)).count(), 10);
            assert!(s.indices(100).iter().all(|&i| s.holds(i)));
        }
    }
}
