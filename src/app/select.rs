//! Which experiments of a script (or of a run's `spec.ron`) `reach run`
//! runs, and where each one's results go.

use std::path::{Path, PathBuf};

use crate::diag::{codes, Diagnostic};
use crate::spec::Spec;

/// Why no experiment could be chosen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SelectError {
    /// `name` is not an experiment of the file, which has `known`.
    Unknown {
        file: PathBuf,
        name: String,
        known: Vec<String>,
    },
    /// The file defines no experiment (`imported`: those its imports do).
    None { file: PathBuf, imported: Vec<String> },
}

impl std::fmt::Display for SelectError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SelectError::Unknown { file, name, known } => write!(
                f,
                "`{}` has no experiment `{name}`; it has: {}",
                file.display(),
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ),
            SelectError::None { file, imported } if imported.is_empty() => {
                write!(f, "`{}` defines no experiment to run", file.display())
            }
            SelectError::None { file, imported } => write!(
                f,
                "`{}` defines no experiment of its own; imported experiments run only when named: {}",
                file.display(),
                imported.join(", ")
            ),
        }
    }
}

impl std::error::Error for SelectError {}

impl From<SelectError> for Diagnostic {
    fn from(e: SelectError) -> Self {
        match &e {
            SelectError::Unknown { name, known, .. } => Diagnostic::error(codes::UNKNOWN_EXPERIMENT, e.to_string())
                .maybe_help(crate::diag::did_you_mean(name, known.iter().map(String::as_str))),
            SelectError::None { .. } => Diagnostic::error(codes::NO_EXPERIMENT, e.to_string()),
        }
    }
}

/// The experiments of `spec` (read from `file`) to run: `only`, or every
/// experiment of the root script, in id order. An imported experiment runs
/// only when named: by its id (`lib.reach::sweep`), or by its own name
/// when no experiment of the root and no other import has that name.
pub fn experiments(spec: &Spec, file: &Path, only: Option<&str>) -> Result<Vec<String>, SelectError> {
    let root: Vec<&String> = spec.experiments.keys().filter(|id| !id.contains("::")).collect();
    let imported: Vec<&String> = spec.experiments.keys().filter(|id| id.contains("::")).collect();
    let short = |id: &str| id.rsplit("::").next().unwrap_or(id).to_string();
    let chosen: Vec<String> = match only {
        Some(name) => {
            let by_short: Vec<&&String> = imported.iter().filter(|id| short(id) == name).collect();
            match root.iter().chain(&imported).find(|id| id.as_str() == name) {
                Some(id) => vec![(*id).clone()],
                None if by_short.len() == 1 => vec![(*by_short[0]).clone()],
                None => {
                    // the root's own, then the imported ones by id
                    let known = root.iter().chain(&imported).map(|s| s.to_string()).collect();
                    return Err(SelectError::Unknown {
                        file: file.to_path_buf(),
                        name: name.to_string(),
                        known,
                    });
                }
            }
        }
        None => root.iter().map(|s| s.to_string()).collect(),
    };
    if chosen.is_empty() {
        return Err(SelectError::None {
            file: file.to_path_buf(),
            imported: imported.iter().map(|s| s.to_string()).collect(),
        });
    }
    Ok(chosen)
}

/// Where experiment `id`'s results (or checkpoints) go when `dir` is given
/// for all `count` experiments run: `dir` itself for one, `dir/id` for several.
pub fn dir_for(dir: &Path, id: &str, count: usize) -> PathBuf {
    if count > 1 {
        dir.join(id)
    } else {
        dir.to_path_buf()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::{check_source, MemoryLoader};

    fn spec(script: &str) -> Spec {
        check_source("a.reach", script, &MemoryLoader::default())
            .spec
            .expect("the script checks")
    }

    const TWO: &str = "maze m {\n  map: \"\"\"\n  S.G\n  \"\"\"\n}\nenv e = grid_maze(m)\n\
                       agent a {\n  policy: random()\n}\n\
                       experiment one {\n  env: e\n  agents: [a]\n  budget: 10 steps\n}\n\
                       experiment two {\n  env: e\n  agents: [a]\n  budget: 10 steps\n}\n";

    #[test]
    fn every_root_experiment_or_the_one_named() {
        let s = spec(TWO);
        let f = Path::new("x.reach");
        assert_eq!(experiments(&s, f, None).unwrap(), ["one", "two"]);
        assert_eq!(experiments(&s, f, Some("two")).unwrap(), ["two"]);
        let e = experiments(&s, f, Some("three")).unwrap_err();
        assert_eq!(e.to_string(), "`x.reach` has no experiment `three`; it has: one, two");
    }

    #[test]
    fn a_script_without_experiments_has_none_to_run() {
        let s = spec("maze m {\n  map: \"\"\"\n  S.G\n  \"\"\"\n}\n");
        let f = Path::new("x.reach");
        assert_eq!(
            experiments(&s, f, None).unwrap_err().to_string(),
            "`x.reach` defines no experiment to run"
        );
        assert_eq!(
            experiments(&s, f, Some("a")).unwrap_err().to_string(),
            "`x.reach` has no experiment `a`; it has: none"
        );
    }

    #[test]
    fn imported_experiments_run_only_when_named() {
        let mut files = MemoryLoader::new();
        files.insert("lib.reach", TWO.replace("experiment two", "experiment three"));
        files.insert(
            "other.reach",
            "use \"./lib.reach\"::{e, a}\nexperiment three {\n  env: e\n  agents: [a]\n  budget: 10 steps\n}\n",
        );
        let root = "use \"./lib.reach\"\nexperiment mine {\n  env: e\n  agents: [a]\n  budget: 10 steps\n}\n";
        let s = check_source("a.reach", root, &files).spec.expect("checks");
        let f = Path::new("a.reach");
        assert_eq!(experiments(&s, f, None).unwrap(), ["mine"], "the import's are not run");
        assert_eq!(
            experiments(&s, f, Some("one")).unwrap(),
            ["lib.reach::one"],
            "by its own name"
        );
        assert_eq!(
            experiments(&s, f, Some("lib.reach::three")).unwrap(),
            ["lib.reach::three"]
        );
        // only the imports have experiments: say how to run one
        let s = check_source("a.reach", "use \"./lib.reach\"\n", &files)
            .spec
            .expect("checks");
        assert_eq!(
            experiments(&s, f, None).unwrap_err().to_string(),
            "`a.reach` defines no experiment of its own; imported experiments run only when named: \
             lib.reach::one, lib.reach::three"
        );
        // a selective import brings the experiments it names, and no others
        let c = check_source("a.reach", "use \"./other.reach\"::{three}\n", &files);
        let s = c.spec.unwrap_or_else(|| panic!("{:?}", c.diagnostics));
        assert_eq!(experiments(&s, f, Some("three")).unwrap(), ["other.reach::three"]);
        let e = experiments(&s, f, Some("one")).unwrap_err().to_string();
        assert_eq!(e, "`a.reach` has no experiment `one`; it has: other.reach::three");
    }

    #[test]
    fn several_experiments_get_a_directory_each() {
        assert_eq!(dir_for(Path::new("out"), "one", 1), Path::new("out"));
        assert_eq!(dir_for(Path::new("out"), "one", 2), Path::new("out/one"));
    }
}
