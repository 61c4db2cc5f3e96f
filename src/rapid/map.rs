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

    /// An index for many look-ups: [`MapIndex::lookup`] answers as [`SourceMap::lookup`]
    /// does, in logarithmic time where the regions nest (as the emitter writes them).
    pub fn index(&self) -> MapIndex<'_> {
        let mut modules: Vec<(&str, Vec<usize>)> = Vec::new();
        let mut by_name: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
        for (i, e) in self.entries.iter().enumerate() {
            let m = *by_name.entry(&e.module).or_insert_with(|| {
                modules.push((&e.module, Vec::new()));
                modules.len() - 1
            });
            modules[m].1.push(i);
        }
        let modules = modules
            .into_iter()
            .map(|(name, mut ids)| {
                // by start; of those with one start the widest first, and of equal regions
                // the earliest last, so that the last candidate is the one `lookup` picks
                ids.sort_by(|&a, &b| {
                    let (x, y) = (&self.entries[a], &self.entries[b]);
                    x.start_line.cmp(&y.start_line).then(y.end_line.saturating_sub(y.start_line).cmp(&x.end_line.saturating_sub(x.start_line))).then(b.cmp(&a))
                });
                // each region's enclosing region, by a sweep with the open regions on a
                // stack; regions that cross instead of nesting make the index give up
                let mut parent = vec![usize::MAX; ids.len()];
                let mut open: Vec<usize> = Vec::new();
                let mut nested = true;
                for (k, &id) in ids.iter().enumerate() {
                    let e = &self.entries[id];
                    while let Some(&top) = open.last() {
                        if self.entries[ids[top]].end_line < e.start_line {
                            open.pop();
                        } else {
                            break;
                        }
                    }
                    if let Some(&top) = open.last() {
                        if self.entries[ids[top]].end_line < e.end_line {
                            nested = false;
                        }
                        parent[k] = top;
                    }
                    open.push(k);
                }
                let starts = ids.iter().map(|&i| self.entries[i].start_line).collect();
                (name, ModuleIndex { ids, starts, parent, nested })
            })
            .collect();
        MapIndex { map: self, modules }
    }
}

/// The regions of one module for [`MapIndex`].
#[derive(Debug)]
struct ModuleIndex {
    /// Entry indices, by start line.
    ids: Vec<usize>,
    /// Their start lines.
    starts: Vec<usize>,
    /// Position (in `ids`) of each one's enclosing region, `usize::MAX` for none.
    parent: Vec<usize>,
    /// Every two regions nest or are apart.
    nested: bool,
}

/// A [`SourceMap`] indexed by module and line ([`SourceMap::index`]).
#[derive(Debug)]
pub struct MapIndex<'a> {
    map: &'a SourceMap,
    modules: std::collections::HashMap<&'a str, ModuleIndex>,
}

impl<'a> MapIndex<'a> {
    /// The innermost region of `module` containing `line`, as [`SourceMap::lookup`].
    pub fn lookup(&self, module: &str, line: usize) -> Option<&'a MapEntry> {
        let m = self.modules.get(module)?;
        if !m.nested {
            return self.map.lookup(module, line);
        }
        // the last region starting at or before the line, then out through the regions
        // that enclose it until one reaches the line: in a nesting, that is the innermost
        let mut k = m.starts.partition_point(|&s| s <= line).checked_sub(1)?;
        loop {
            let e = &self.map.entries[m.ids[k]];
            if line <= e.end_line {
                return Some(e);
            }
            k = m.parent[k];
            if k == usize::MAX {
                return None;
            }
        }
    }
}
