//! The source map of `--map FILE`: which task, action, skill and motion-net state each
//! line range of an emitted module implements.

use std::fmt;
use std::ops::Deref;
use std::sync::Arc;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Text that many regions share (an arm's, task's or skill's name is in every region of it,
/// and the module name in all of them): one allocation, cloned by reference count, and
/// serialized as a plain string.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Text(Arc<str>);

impl Deref for Text {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}

impl fmt::Debug for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&*self.0, f)
    }
}

impl fmt::Display for Text {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<&str> for Text {
    fn from(s: &str) -> Self {
        Text(Arc::from(s))
    }
}

impl From<String> for Text {
    fn from(s: String) -> Self {
        Text(Arc::from(s))
    }
}

impl PartialEq<str> for Text {
    fn eq(&self, other: &str) -> bool {
        &*self.0 == other
    }
}

impl PartialEq<&str> for Text {
    fn eq(&self, other: &&str) -> bool {
        &*self.0 == *other
    }
}

impl Serialize for Text {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(Text::from)
    }
}

/// What a block of RAPID comes from. Fields are the plan's and skill's own names, unsanitized
/// (JSON escapes them), `None` where the block is not that specific.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Origin {
    /// Arm (motion task) the block runs on.
    pub arm: Option<Text>,
    /// Assembly task.
    pub task: Option<Text>,
    /// Plan action.
    pub action: Option<Text>,
    /// Skill template and its parametrization number.
    pub skill: Option<Text>,
    /// Motion-net state.
    pub state: Option<Text>,
}

/// One region: lines `start_line..=end_line` (1-based) of `module`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct MapEntry {
    /// Module name.
    pub module: Text,
    /// First line.
    pub start_line: usize,
    /// Last line (inclusive).
    pub end_line: usize,
    /// Where it comes from.
    #[serde(flatten)]
    pub origin: Origin,
}

/// All regions of all emitted modules, outermost first within a module.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SourceMap {
    /// The regions.
    pub entries: Vec<MapEntry>,
}

impl SourceMap {
    /// The innermost region of `module` containing `line`.
    pub fn lookup(&self, module: &str, line: usize) -> Option<&MapEntry> {
        self.entries
            .iter()
            .filter(|e| *e.module == *module && e.start_line <= line && line <= e.end_line)
            .min_by_key(|e| e.end_line - e.start_line)
    }
}
