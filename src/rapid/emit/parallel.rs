//! The skill PROCs of a large module written in parallel runs, and the module assembled
//! from them in module order.

#[allow(clippy::wildcard_imports)]
use super::*;

/// Longest run of instances written on one thread when the PROCs are spilled.
const SPILLED_RUN: usize = 256;

/// What the sequential pass decides for an instance before its PROCs are written in
/// parallel: its task frame and speed names, and the declarations of those it is the
/// first to use (they go before its own, as in the sequential module).
pub(super) struct InstPre {
    pub(super) wobj: String,
    pub(super) frame_const: String,
    pub(super) speed: String,
    pub(super) decls: Option<Writer>,
}

/// The skill PROCs of a run of instances, written on one thread.
pub(super) struct Chunk {
    pub(super) decls: Writer,
    pub(super) procs: Writer,
    pub(super) errors: Vec<RapidError>,
    pub(super) max_retry_edges: usize,
    pub(super) uses_angles: bool,
}

impl<'a> Emitter<'a> {
    /// The skill PROCs of `items` written in parallel, in runs of consecutive instances on
    /// the current rayon pool, each run into buffers of its own. `None` when the names the
    /// runs gave out on their own are not the sequential ones (see [`LocalNamer`]); the
    /// emitter's state is then as it was before, for the sequential pass.
    ///
    /// Only the task frames and speeds are decided here first, in module order: they are
    /// shared between instances and declared where first used. Everything else an instance
    /// writes depends on itself and the names given out before its PROCs.
    ///
    /// With a `spill`, the runs are written a few at a time and each one's PROC text goes to
    /// the spill file as soon as its turn comes (the runs' declarations stay: they come
    /// first in the module). The second value says whether the PROCs were spilled.
    pub(super) fn parallel_skills(&mut self, items: &[Item<'a>], arm_names: &[ArmNames], mut spill: Option<&mut Spill>) -> Option<(Vec<Chunk>, bool)> {
        let mark = match &self.namer {
            Names::Global(n) => n.mark(),
            Names::Local(_) => return None,
        };
        let opts = self.opts;
        let indent = indent_of(opts);
        let mut pres = Vec::with_capacity(items.len());
        let mut spare = Writer::new(&opts.module, indent);
        spare.set_level(1);
        for &(_, inst, _) in items {
            std::mem::swap(&mut self.decls, &mut spare);
            let (wobj, frame_const) = self.wobj_for(inst);
            let speed = self.speed_for(inst.speed);
            std::mem::swap(&mut self.decls, &mut spare);
            let decls = if spare.is_empty() {
                None
            } else {
                let mut fresh = Writer::new(&opts.module, indent);
                fresh.set_level(1);
                Some(std::mem::replace(&mut spare, fresh))
            };
            pres.push(InstPre { wobj, frame_const, speed, decls });
        }
        let threads = rayon::current_num_threads().max(1);
        // Spilled, smaller runs keep less text in memory at once; the text is the same for
        // any run length (the names are checked to be the sequential ones below).
        let run = (items.len() / (8 * threads)).clamp(8, if spill.is_some() { SPILLED_RUN } else { 4096 });
        let this: &Emitter<'a> = self;
        let Names::Global(base) = &this.namer else { return None };
        let write_run = |(its, ps): (&[Item<'a>], &[InstPre])| {
            let mut local = LocalNamer::new(base);
            let (names, states, n) = its.iter().fold((0usize, 0usize, 0usize), |(a, s, n), (_, i, _)| (a + names_of(i), s + i.states.len(), n + 1));
            local.reserve_names(names.min(1 << 24));
            let mut e = Emitter::new(this.prog, opts, Names::Local(local), Arc::clone(&this.keys), this.uses_force_pers);
            e.arm_texts.clone_from(&this.arm_texts);
            e.decls = Writer::with_capacity(&opts.module, indent, names.saturating_mul(110).min(1 << 30));
            e.decls.set_level(1);
            let mut procs = Writer::with_capacity(&opts.module, indent, states.saturating_mul(800).saturating_add(n.saturating_mul(1200)).min(1 << 30));
            procs.reserve_regions(states.saturating_add(n.saturating_mul(3)).min(1 << 24));
            procs.set_level(1);
            for (&(ai, inst, coordinated), pre) in its.iter().zip(ps) {
                let (Some(arm), Some(names)) = (this.prog.arms.get(ai), arm_names.get(ai)) else { continue };
                e.skill_procs(&mut procs, arm, ai + 1, names, inst, coordinated, Some(pre));
            }
            (e.namer, Chunk { decls: e.decls, procs, errors: e.errors, max_retry_edges: e.max_retry_edges, uses_angles: e.uses_angles })
        };
        let chunks: Vec<(Names<'_>, Chunk)> = match spill.as_deref_mut() {
            None => items.par_chunks(run).zip(pres.par_chunks(run)).map(write_run).collect(),
            Some(file) => {
                // A window of two runs per thread: every thread busy, little text waiting.
                let window = run.saturating_mul(2 * threads);
                let mut all = Vec::with_capacity(items.len().div_ceil(run));
                for (its, ps) in items.chunks(window).zip(pres.chunks(window)) {
                    let mut done: Vec<(Names<'_>, Chunk)> = its.par_chunks(run).zip(ps.par_chunks(run)).map(write_run).collect();
                    for (_, c) in &mut done {
                        c.procs.drain_text(|t| file.push(t));
                        c.decls.shrink();
                    }
                    all.append(&mut done);
                }
                all
            }
        };
        let locals: Vec<&LocalNamer> = chunks.iter().filter_map(|(n, _)| if let Names::Local(n) = n { Some(n) } else { None }).collect();
        let same = locals.len() == chunks.len() && LocalNamer::all_distinct(&locals);
        drop(locals);
        let chunks: Vec<Chunk> = chunks.into_iter().map(|(_, c)| c).collect();
        if same {
            return Some((chunks, spill.is_some()));
        }
        drop(chunks);
        if let Some(file) = spill {
            file.clear();
        }
        // Only the frames and speeds decided above were named since the mark, and nothing
        // else filled these tables.
        if let Names::Global(n) = &mut self.namer {
            n.rollback(mark);
        }
        self.wobjs.clear();
        self.frame_literals.clear();
        self.speeds.clear();
        self.frame_names.clear();
        self.speed_names.clear();
        FALLBACKS.with(|f| f.set(f.get() + 1));
        None
    }

    /// The module from the parallel runs: the head, each run's declarations, the state
    /// variables, the sequence PROCs, each run's PROCs, as pieces in module order (joined
    /// only for callers that want one string), the runs' source-map regions moved down by
    /// the lines before them.
    ///
    /// With `spilled`, the runs' PROC text is in the spill file, and the piece that stands
    /// for it goes where they would be.
    pub(super) fn assemble(&mut self, procs: Writer, chunks: Vec<Chunk>, spilled: bool, arm_names: &[ArmNames], needs_force: bool) -> Pieces {
        let opts = self.opts;
        let indent = indent_of(opts);
        let mut decl_parts = Vec::with_capacity(chunks.len());
        let mut proc_parts = Vec::with_capacity(chunks.len());
        for c in chunks {
            self.errors.extend(c.errors);
            self.max_retry_edges = self.max_retry_edges.max(c.max_retry_edges);
            self.uses_angles |= c.uses_angles;
            decl_parts.push(c.decls);
            proc_parts.push(c.procs);
        }
        let head = std::mem::replace(&mut self.decls, Writer::new(&opts.module, indent));
        let mut state = Writer::new(&opts.module, indent);
        state.set_level(1);
        self.state_declarations(&mut state);
        let mut tail = Writer::new(&opts.module, indent);
        tail.set_level(1);
        if self.uses_angles {
            angdiff_func(&mut tail);
        }
        // The runs' PROCs follow the sequence PROCs.
        let first_run = decl_parts.len() + 3;
        let runs = proc_parts.len();
        let parts: Vec<Writer> = std::iter::once(head).chain(decl_parts).chain([state, procs]).chain(proc_parts).chain([tail]).collect();
        let regions: usize = parts.iter().map(|p| p.regions.len()).sum();
        let mut entries = Vec::with_capacity(regions);
        let mut texts = Vec::with_capacity(parts.len() + 1);
        let mut lines = 0;
        let mut spilled_bytes = 0u64;
        for (k, p) in parts.into_iter().enumerate() {
            let n = p.lines();
            spilled_bytes += p.drained() as u64;
            let (t, rs) = p.finish();
            if !(spilled && (first_run..first_run + runs).contains(&k)) {
                texts.push(Piece::Text(t));
            } else if k + 1 == first_run + runs {
                texts.push(Piece::Spilled(spilled_bytes));
            }
            entries.extend(rs.into_iter().map(|mut r| {
                r.start_line += lines;
                r.end_line += lines;
                r
            }));
            lines += n;
        }
        texts.push(Piece::Text("ENDMODULE\n".to_string()));
        self.finish_module(texts, entries, arm_names, needs_force)
    }

}

/// `texts` joined, copied into the result on all threads: the copy of a module of tens of
/// MB is mostly page faults of the fresh buffer, which then happen in parallel too.
pub(super) fn concat_parallel(texts: &[String]) -> String {
    let total: usize = texts.iter().map(String::len).sum();
    let mut buf = vec![0u8; total];
    let mut dsts: Vec<&mut [u8]> = Vec::with_capacity(texts.len());
    let mut rest: &mut [u8] = &mut buf;
    for t in texts {
        // The lengths add up to the buffer's, so every split is in range.
        let Some((d, r)) = std::mem::take(&mut rest).split_at_mut_checked(t.len()) else { break };
        dsts.push(d);
        rest = r;
    }
    dsts.into_par_iter().zip(texts.par_iter()).for_each(|(d, t)| d.copy_from_slice(t.as_bytes()));
    // Joined UTF-8 texts are UTF-8, so the check (a fast pass over ASCII) cannot fail.
    String::from_utf8(buf).unwrap_or_else(|_| texts.concat())
}
