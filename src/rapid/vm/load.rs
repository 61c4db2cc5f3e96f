//! Loading: a task's modules become one [`Program`] with every name resolved (locals,
//! task data, shared persistents, the controller's signals and mechanical units, built-in
//! constants, routines), the way a controller links a program when it is loaded: an
//! unknown name or a construct outside the subset is an error with its line.

use std::collections::HashMap;

use super::ast::{self, ArgKind, ExprKind, Ident, Pos, Storage};
use super::builtins::{self, Func, Instr};
use super::code::{Arg, Data, Expr, LoadError, Param, PExpr, PlaceRef, Program, Root, Routine, Step, Stmt, StmtKind};
use super::value::{Opaque, Ty, Value};

/// Names the controller defines outside the modules: I/O signals and mechanical units.
#[derive(Debug, Clone, Default)]
pub struct Environment {
    /// Signal name (lowercase) to its handle.
    pub signals: HashMap<String, u64>,
    /// Mechanical unit name (lowercase) to its controller index.
    pub units: HashMap<String, u64>,
}

/// The table of persistents shared by name across every task.
#[derive(Debug, Clone, Default)]
pub struct PersTable {
    /// Slot by lowercase name.
    pub index: HashMap<String, u32>,
    /// The first declaration of each slot (its type and initial value).
    pub decls: Vec<Data>,
}

struct Scope<'a> {
    task: &'a HashMap<String, u32>,
    module_local: &'a HashMap<(u32, String), u32>,
    pers: &'a HashMap<String, u32>,
    routines: &'a HashMap<String, u32>,
    local_routines: &'a HashMap<(u32, String), u32>,
    env: &'a Environment,
    module: u32,
    locals: Vec<(String, u32)>,
    n_locals: u32,
}

fn ty_of(ty: &Ident, module: u32) -> Result<Ty, LoadError> {
    Ty::named(&ty.key).ok_or_else(|| LoadError::Unsupported(format!("data type `{}`", ty.text), ty.pos, module))
}

fn const_usize(e: &ast::Expr, module: u32) -> Result<usize, LoadError> {
    match e.kind {
        ExprKind::Num(v) if v >= 1.0 && v.fract() == 0.0 && v <= 1.0e6 => Ok(v as usize),
        _ => Err(LoadError::Semantic("an array dimension must be a whole number from 1 to 1000000".into(), "write the dimension as a number literal".into(), e.pos, module)),
    }
}

fn template(decl: &ast::DataDecl, module: u32) -> Result<Value, LoadError> {
    let ty = ty_of(&decl.ty, module)?;
    let dims = decl.dims.iter().map(|d| const_usize(d, module)).collect::<Result<Vec<_>, _>>()?;
    Ok(Value::array(&dims, &ty.default_value()))
}

/// Loads the modules of one task against the shared persistent table (which it extends).
pub fn load(modules: &[&ast::Module], env: &Environment, pers: &mut PersTable) -> Result<Program, LoadError> {
    let mut task_index: HashMap<String, u32> = HashMap::new();
    let mut module_local: HashMap<(u32, String), u32> = HashMap::new();
    let mut task_data = Vec::new();
    let mut task_pers = Vec::new();
    let mut routines_idx: HashMap<String, u32> = HashMap::new();
    let mut local_routines: HashMap<(u32, String), u32> = HashMap::new();
    let mut n_routines = 0u32;
    // Pass 1: declarations, so routines may use names declared after them.
    for (mi, m) in modules.iter().enumerate() {
        let mi = mi as u32;
        for d in &m.data {
            let tpl = template(d, mi)?;
            let data = Data { name: d.name.text.clone(), storage: d.storage, template: tpl.clone(), init: None, module: mi, pos: d.pos };
            if d.storage == Storage::Pers {
                if d.local {
                    return Err(LoadError::Unsupported("LOCAL PERS".into(), d.pos, mi));
                }
                let slot = match pers.index.get(&d.name.key) {
                    Some(s) => {
                        let prev = &pers.decls[*s as usize];
                        if prev.template.type_name() != tpl.type_name() || nums_len(&prev.template) != nums_len(&tpl) {
                            return Err(LoadError::Semantic(
                                format!("persistent `{}` is declared as {} here and differently in another task", d.name.text, d.ty.text),
                                "a PERS shared by name must have the same type in every task".into(),
                                d.pos,
                                mi,
                            ));
                        }
                        *s
                    }
                    None => {
                        let s = pers.decls.len() as u32;
                        pers.index.insert(d.name.key.clone(), s);
                        pers.decls.push(data.clone());
                        s
                    }
                };
                task_pers.push((d.name.key.clone(), slot));
                continue;
            }
            let slot = task_data.len() as u32;
            let dup = if d.local { module_local.insert((mi, d.name.key.clone()), slot).is_some() } else { task_index.insert(d.name.key.clone(), slot).is_some() };
            if dup {
                return Err(LoadError::Semantic(format!("`{}` is declared twice", d.name.text), "rename one of the declarations".into(), d.name.pos, mi));
            }
            task_data.push(data);
        }
        for r in &m.routines {
            let dup = if r.local {
                local_routines.insert((mi, r.name.key.clone()), n_routines).is_some()
            } else {
                routines_idx.insert(r.name.key.clone(), n_routines).is_some()
            };
            if dup {
                return Err(LoadError::Semantic(format!("routine `{}` is defined twice", r.name.text), "rename one of the routines".into(), r.name.pos, mi));
            }
            n_routines += 1;
        }
    }
    let pers_map: HashMap<String, u32> = task_pers.iter().cloned().collect();
    // Pass 2: initial values and routine bodies.
    let mut routines = Vec::new();
    let mut slot = 0usize;
    for (mi, m) in modules.iter().enumerate() {
        let mi = mi as u32;
        let scope = |locals: Vec<(String, u32)>| Scope {
            task: &task_index,
            module_local: &module_local,
            pers: &pers_map,
            routines: &routines_idx,
            local_routines: &local_routines,
            env,
            module: mi,
            n_locals: locals.len() as u32,
            locals,
        };
        for d in &m.data {
            let init = match &d.init {
                Some(e) => Some(scope(Vec::new()).expr(e)?),
                None => None,
            };
            if d.storage == Storage::Pers {
                let s = pers.index[&d.name.key] as usize;
                if pers.decls[s].init.is_none() {
                    pers.decls[s].init = init;
                }
                continue;
            }
            task_data[slot].init = init;
            slot += 1;
        }
        for r in &m.routines {
            routines.push(load_routine(r, &mut scope(Vec::new()))?);
        }
    }
    super::waits::mark(&mut routines);
    for r in routines.iter_mut() {
        super::runs::mark(&mut r.body, &task_data);
        if let Some(h) = &mut r.error {
            super::runs::mark(h, &task_data);
        }
    }
    let mut all_routines = routines_idx;
    for ((_, k), v) in local_routines {
        all_routines.entry(k).or_insert(v);
    }
    Ok(Program { modules: modules.iter().map(|m| m.name.text.clone()).collect(), task_data, pers: task_pers.into_iter().map(|(k, s)| (k, pers.decls[s as usize].clone())).collect(), routines, routine_index: all_routines, task_index })
}

fn nums_len(v: &Value) -> usize {
    match v {
        Value::Arr(e) => e.len(),
        _ => 0,
    }
}

fn load_routine(r: &ast::Routine, sc: &mut Scope) -> Result<Routine, LoadError> {
    let m = sc.module;
    if matches!(r.kind, ast::RoutineKind::Trap) {
        return Err(LoadError::Unsupported("TRAP routines (interrupts)".into(), r.pos, m));
    }
    if !r.error_numbers.is_empty() {
        return Err(LoadError::Unsupported("an ERROR handler with an error-number list".into(), r.pos, m));
    }
    let returns = match &r.kind {
        ast::RoutineKind::Func(t) => Some(ty_of(t, m)?),
        _ => None,
    };
    let mut params = Vec::new();
    let mut locals = Vec::new();
    for g in &r.params {
        for p in &g.alternatives {
            if p.array {
                return Err(LoadError::Unsupported("array parameters `{*}`".into(), p.name.pos, m));
            }
            let ty = ty_of(&p.ty, m)?;
            let s = sc.declare(&p.name);
            locals.push(ty.default_value());
            params.push(Param { key: p.name.key.clone(), ty, by_ref: p.mode != ast::ParamMode::In, optional: g.optional, slot: s });
        }
    }
    let mut local_inits = Vec::new();
    for d in &r.locals {
        if matches!(d.storage, Storage::Pers | Storage::TaskPers) {
            return Err(LoadError::Semantic("a PERS in a routine".into(), "declare persistents at module level".into(), d.pos, m));
        }
        let tpl = template(d, m)?;
        let init = match &d.init {
            Some(e) => Some(sc.expr(e)?),
            None => None,
        };
        let s = sc.declare(&d.name);
        locals.push(tpl);
        if let Some(i) = init {
            local_inits.push((s, i));
        }
    }
    let body = sc.block(&r.body)?;
    let error = match &r.error {
        Some(b) => Some(sc.block(b)?),
        None => None,
    };
    // FOR variables declared while loading the body: one slot each.
    while (locals.len() as u32) < sc.n_locals {
        locals.push(Value::Num(0.0));
    }
    Ok(Routine { name: r.name.text.clone(), module: m, returns, params, locals, local_inits, body, error, waits: true, pos: r.pos })
}

impl Scope<'_> {
    fn declare(&mut self, name: &Ident) -> u32 {
        let s = self.n_locals;
        self.n_locals += 1;
        self.locals.push((name.key.clone(), s));
        s
    }

    fn data(&self, name: &Ident) -> Result<Expr, LoadError> {
        let k = &name.key;
        if let Some((_, s)) = self.locals.iter().rev().find(|(n, _)| n == k) {
            return Ok(Expr::Data(Root::Local(*s)));
        }
        if let Some(s) = self.module_local.get(&(self.module, k.clone())).or_else(|| self.task.get(k)) {
            return Ok(Expr::Data(Root::Task(*s)));
        }
        if let Some(s) = self.pers.get(k) {
            return Ok(Expr::Data(Root::Pers(*s)));
        }
        if k == "errno" {
            return Ok(Expr::Data(Root::ErrNo));
        }
        if let Some(h) = self.env.signals.get(k) {
            return Ok(Expr::Lit(Value::Opaque(Opaque::Signal, *h)));
        }
        if let Some(u) = self.env.units.get(k) {
            return Ok(Expr::Lit(Value::Opaque(Opaque::MecUnit, *u)));
        }
        match k.as_str() {
            "true" => return Ok(Expr::Lit(Value::Bool(true))),
            "false" => return Ok(Expr::Lit(Value::Bool(false))),
            _ => {}
        }
        builtins::constant(k).map(Expr::Lit).ok_or_else(|| LoadError::Unknown(name.clone(), self.module))
    }

    fn routine(&self, name: &Ident) -> Option<u32> {
        self.local_routines.get(&(self.module, name.key.clone())).or_else(|| self.routines.get(&name.key)).copied()
    }

    fn expr(&mut self, e: &ast::Expr) -> Result<PExpr, LoadError> {
        let kind = match &e.kind {
            ExprKind::Num(v) => Expr::Lit(Value::Num(*v)),
            ExprKind::Bool(b) => Expr::Lit(Value::Bool(*b)),
            ExprKind::Str(s) => Expr::Lit(Value::Str(s.as_str().into())),
            ExprKind::Aggregate(items) => Expr::Agg(items.iter().map(|i| self.expr(i).map(|p| p.e)).collect::<Result<_, _>>()?),
            ExprKind::Name(n) => self.data(n)?,
            ExprKind::Component(inner, c) => Expr::Comp(Box::new(self.expr(inner)?.e), c.key.clone().into_boxed_str()),
            ExprKind::Index(inner, idx) => {
                let inner = self.expr(inner)?.e;
                let idx: Vec<Expr> = idx.iter().map(|i| self.expr(i).map(|p| p.e)).collect::<Result<_, _>>()?;
                match (&inner, idx.as_slice()) {
                    (Expr::Data(root), [Expr::Lit(Value::Num(k))]) if super::eval::whole_index(*k).is_some_and(|k| k <= u32::MAX as usize) => Expr::Elem(*root, *k as u32),
                    _ => Expr::Index(Box::new(inner), idx),
                }
            }
            ExprKind::Call { name, args } => {
                let routine = self.routine(name);
                let func = Func::named(&name.key);
                if routine.is_none() && func.is_none() {
                    return Err(LoadError::Unsupported(format!("function `{}`", name.text), name.pos, self.module));
                }
                let args = self.args(args)?;
                match (routine, func) {
                    (Some(r), _) => Expr::User(r, args),
                    (None, Some(f)) => Expr::Builtin(f, args),
                    (None, None) => unreachable!("checked above"),
                }
            }
            ExprKind::Unary(op, inner) => Expr::Un(*op, Box::new(self.expr(inner)?.e)),
            ExprKind::Binary(op, a, b) => Expr::Bin(*op, Box::new(self.expr(a)?.e), Box::new(self.expr(b)?.e)),
        };
        Ok(PExpr { e: kind, pos: e.pos, flat: None })
    }

    fn args(&mut self, args: &[ast::Arg]) -> Result<Vec<Arg>, LoadError> {
        args.iter()
            .map(|a| match &a.kind {
                ArgKind::Required(e) => Ok(Arg { name: None, value: Some(self.expr(e)?), pos: a.pos }),
                ArgKind::Optional { name, value } => {
                    let value = match value {
                        Some(v) => Some(self.expr(v)?),
                        None => None,
                    };
                    Ok(Arg { name: Some(name.key.clone().into_boxed_str()), value, pos: a.pos })
                }
            })
            .collect()
    }

    fn place(&mut self, e: &ast::Expr) -> Result<PlaceRef, LoadError> {
        let mut steps = Vec::new();
        let mut cur = e;
        loop {
            match &cur.kind {
                ExprKind::Component(inner, c) => {
                    steps.push(Step::Comp(c.key.clone().into_boxed_str()));
                    cur = inner;
                }
                ExprKind::Index(inner, idx) => {
                    steps.push(Step::Index(idx.iter().map(|i| self.expr(i)).collect::<Result<_, _>>()?));
                    cur = inner;
                }
                ExprKind::Name(n) => {
                    let root = match self.data(n)? {
                        Expr::Data(r) => r,
                        _ => return Err(LoadError::Semantic(format!("`{}` cannot be assigned", n.text), "assign to a VAR, PERS or parameter".into(), n.pos, self.module)),
                    };
                    steps.reverse();
                    return Ok(PlaceRef { root, steps, pos: e.pos });
                }
                _ => return Err(LoadError::Semantic("this expression cannot be assigned".into(), "assign to a data name, a component or an element".into(), cur.pos, self.module)),
            }
        }
    }

    fn block(&mut self, b: &[ast::Stmt]) -> Result<Vec<Stmt>, LoadError> {
        b.iter().map(|s| self.stmt(s)).collect()
    }

    fn stmt(&mut self, s: &ast::Stmt) -> Result<Stmt, LoadError> {
        use ast::StmtKind as S;
        let kind = match &s.kind {
            S::Assign { target, value } => StmtKind::Assign(self.place(target)?, flat(self.expr(value)?)),
            S::Call { name, args } => {
                let routine = self.routine(name);
                let instr = Instr::named(&name.key);
                if routine.is_none() && instr.is_none() {
                    return Err(LoadError::Unsupported(format!("instruction `{}`", name.text), name.pos, self.module));
                }
                let a = self.args(args)?;
                match (routine, instr) {
                    (Some(r), _) => StmtKind::User(r, a),
                    (None, Some(i)) => StmtKind::Builtin(i, a),
                    (None, None) => unreachable!("checked above"),
                }
            }
            S::If { branches, otherwise } => {
                let br = branches.iter().map(|(c, b)| Ok((flat(self.expr(c)?), self.block(b)?))).collect::<Result<_, LoadError>>()?;
                let ot = match otherwise {
                    Some(b) => Some(self.block(b)?),
                    None => None,
                };
                StmtKind::If(br, ot)
            }
            S::For { var, from, to, step, body } => {
                let from = self.expr(from)?;
                let to = self.expr(to)?;
                let step = match step {
                    Some(e) => Some(self.expr(e)?),
                    None => None,
                };
                let mark = self.locals.len();
                let slot = self.declare(var);
                let body = self.block(body)?;
                // The loop variable is visible in the loop only (RAPID kernel, FOR).
                self.locals.truncate(mark);
                StmtKind::For { slot, from, to, step, body }
            }
            S::While { cond, body } => StmtKind::While(flat(self.expr(cond)?), self.block(body)?),
            S::Test { subject, cases, default } => {
                let subj = self.expr(subject)?;
                let cs = cases.iter().map(|(vals, b)| Ok((vals.iter().map(|v| self.expr(v)).collect::<Result<_, LoadError>>()?, self.block(b)?))).collect::<Result<_, LoadError>>()?;
                let d = match default {
                    Some(b) => Some(self.block(b)?),
                    None => None,
                };
                StmtKind::Test(subj, cs, d)
            }
            S::Return(v) => StmtKind::Return(match v {
                Some(e) => Some(self.expr(e)?),
                None => None,
            }),
            S::Raise(v) => StmtKind::Raise(match v {
                Some(e) => Some(self.expr(e)?),
                None => None,
            }),
            S::Retry => StmtKind::Retry,
            S::TryNext => StmtKind::TryNext,
            S::Exit => StmtKind::Exit,
        };
        Ok(Stmt { kind, waits: true, run: 0, store: None, pos: s.pos })
    }
}

/// `e` with its flat code, where it has one (`flat`): for the expressions a task may
/// evaluate every cycle.
fn flat(mut e: PExpr) -> PExpr {
    e.flat = super::flat::compile(&e.e).map(Box::new);
    e
}

/// The position of a load error, for messages.
pub fn error_pos(e: &LoadError) -> Pos {
    match e {
        LoadError::Unknown(i, _) => i.pos,
        LoadError::Unsupported(_, p, _) | LoadError::Semantic(_, _, p, _) => *p,
    }
}
