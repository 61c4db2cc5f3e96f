//! The loaded form of a task's modules: every name resolved to a slot (routine local, task
//! data, shared persistent, built-in) when the program is loaded, as a controller links a
//! program, so an unknown name is a load error with its line and the run needs no look-ups.

use std::collections::HashMap;

use super::ast::{self, BinOp, Ident, Pos, UnOp};
use super::builtins::{Func, Instr};
use super::value::{Ty, Value};

/// Where a data name lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Root {
    /// A routine local or parameter: slot in the frame.
    Local(u32),
    /// Task data (VAR, CONST, TASK PERS of the task's modules): slot in the task.
    Task(u32),
    /// A persistent shared by every task that declares it: slot in the shared table.
    Pers(u32),
    /// The task's `ERRNO`.
    ErrNo,
}

/// A resolved expression.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A literal or built-in constant.
    Lit(Value),
    /// A data name.
    Data(Root),
    /// `e.component` (lowercase).
    Comp(Box<Expr>, Box<str>),
    /// `e{i, ...}`.
    Index(Box<Expr>, Vec<Expr>),
    /// `data{k}`: an element of a data name at a whole-number literal index (1-based), the
    /// form of nearly every read of the background task, resolved when the program is
    /// loaded so that a read is one look-up.
    Elem(Root, u32),
    /// A call of a FUNC of the program.
    User(u32, Vec<Arg>),
    /// A built-in function.
    Builtin(Func, Vec<Arg>),
    /// `[a, b]`.
    Agg(Vec<Expr>),
    /// Unary operator.
    Un(UnOp, Box<Expr>),
    /// Binary operator.
    Bin(BinOp, Box<Expr>, Box<Expr>),
}

/// An expression with the position of its first token.
#[derive(Debug, Clone, PartialEq)]
pub struct PExpr {
    /// The expression.
    pub e: Expr,
    /// Where it is.
    pub pos: Pos,
    /// Its flat code, compiled for the expressions a task may evaluate every cycle
    /// (assigned values, IF and WHILE conditions) when they are arithmetic or truth
    /// expressions (`flat`).
    pub flat: Option<Box<super::flat::Code>>,
}

/// A resolved argument: positional, or optional by (lowercase) name.
#[derive(Debug, Clone, PartialEq)]
pub struct Arg {
    /// None for a required argument, the parameter name for an optional one.
    pub name: Option<Box<str>>,
    /// The value (None for a switch).
    pub value: Option<PExpr>,
    /// Where it is.
    pub pos: Pos,
}

/// One step from a data name to a part of it.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// A component (lowercase).
    Comp(Box<str>),
    /// Array indices.
    Index(Vec<PExpr>),
}

/// Something that can be assigned: a data name and a path into it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceRef {
    /// The data.
    pub root: Root,
    /// The path.
    pub steps: Vec<Step>,
    /// Where it is.
    pub pos: Pos,
}

/// A resolved statement.
#[derive(Debug, Clone, PartialEq)]
pub enum StmtKind {
    /// `place := value;`
    Assign(PlaceRef, PExpr),
    /// A call of a PROC of the program.
    User(u32, Vec<Arg>),
    /// A built-in instruction.
    Builtin(Instr, Vec<Arg>),
    /// IF / ELSEIF / ELSE.
    If(Vec<(PExpr, Vec<Stmt>)>, Option<Vec<Stmt>>),
    /// FOR with its loop variable's local slot.
    For {
        /// Loop variable slot.
        slot: u32,
        /// First value.
        from: PExpr,
        /// Last value.
        to: PExpr,
        /// Step.
        step: Option<PExpr>,
        /// Body.
        body: Vec<Stmt>,
    },
    /// WHILE.
    While(PExpr, Vec<Stmt>),
    /// TEST.
    Test(PExpr, Vec<(Vec<PExpr>, Vec<Stmt>)>, Option<Vec<Stmt>>),
    /// RETURN.
    Return(Option<PExpr>),
    /// RAISE.
    Raise(Option<PExpr>),
    /// RETRY.
    Retry,
    /// TRYNEXT.
    TryNext,
    /// EXIT.
    Exit,
}

/// A statement with its position.
#[derive(Debug, Clone, PartialEq)]
pub struct Stmt {
    /// What it does.
    pub kind: StmtKind,
    /// It may suspend the task (see `waits`): run as a future; otherwise it runs to its
    /// end at once, without one.
    pub waits: bool,
    /// The length of the straight run of assignments that starts here, 0 for none
    /// (`runs`).
    pub run: u32,
    /// Where the assignment stores its number, when a run may take it.
    pub store: Option<super::runs::Store>,
    /// Where it is.
    pub pos: Pos,
}

/// A parameter of a routine, as the call binds it.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Lowercase name.
    pub key: String,
    /// Its type.
    pub ty: Ty,
    /// Passed by reference (VAR, PERS, INOUT): copied back on return.
    pub by_ref: bool,
    /// Optional (`\`).
    pub optional: bool,
    /// Local slot.
    pub slot: u32,
}

/// A loaded routine.
#[derive(Debug, Clone, PartialEq)]
pub struct Routine {
    /// The name as written.
    pub name: String,
    /// The module it is in.
    pub module: u32,
    /// FUNC return type, None for a PROC.
    pub returns: Option<Ty>,
    /// Parameters in order (alternatives flattened).
    pub params: Vec<Param>,
    /// Initial values of the locals (parameters, routine data, FOR variables), by slot.
    pub locals: Vec<Value>,
    /// Routine data with initial expressions: (slot, init), evaluated at each call.
    pub local_inits: Vec<(u32, PExpr)>,
    /// The body.
    pub body: Vec<Stmt>,
    /// The ERROR handler.
    pub error: Option<Vec<Stmt>>,
    /// A call of it may suspend the task (a wait in it, its handler or a routine it calls).
    pub waits: bool,
    /// Where it starts.
    pub pos: Pos,
}

/// One data declaration of a task's modules.
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// The name as written.
    pub name: String,
    /// Storage class.
    pub storage: ast::Storage,
    /// The initial value's shape (type and dimensions).
    pub template: Value,
    /// The initial value, if written.
    pub init: Option<PExpr>,
    /// The module it is in.
    pub module: u32,
    /// Where it is.
    pub pos: Pos,
}

/// The loaded program of one task.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    /// Module names, by index.
    pub modules: Vec<String>,
    /// Task data (VAR, CONST, TASK PERS), by slot.
    pub task_data: Vec<Data>,
    /// Shared persistents the task declares: (shared name key, declaration).
    pub pers: Vec<(String, Data)>,
    /// Routines, by index.
    pub routines: Vec<Routine>,
    /// Routine index by lowercase name.
    pub routine_index: HashMap<String, u32>,
    /// The slot of each task data name (lowercase), for the run layer's look-ups.
    pub task_index: HashMap<String, u32>,
}

impl Program {
    /// The routine called `name` (any case).
    pub fn routine(&self, name: &str) -> Option<u32> {
        self.routine_index.get(&name.to_ascii_lowercase()).copied()
    }
}

/// A name the loader could not resolve, or a construct it refuses.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadError {
    /// Unknown name.
    Unknown(Ident, u32),
    /// Unsupported construct: what, where, module.
    Unsupported(String, Pos, u32),
    /// Semantic error: message, hint, where, module.
    Semantic(String, String, Pos, u32),
}

