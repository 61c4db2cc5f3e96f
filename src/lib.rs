//! skillc: skill templates to checked, linked, executable robot programs.
//!
//! The pipeline, one module per stage: [`parse`] (text to AST), [`lower`] (AST to
//! [`ir::SkillTemplate`]), [`check`] (static rules); [`library`] runs them over a set of
//! skill files. The core never prints; the CLI renders.

pub mod ast;
pub mod cell;
pub mod check;
pub mod controller;
pub mod decimal;
pub mod diagnostic;
pub mod dims;
pub mod estimate;
pub mod explain;
pub mod fmt;
pub mod graph;
pub mod harness;
pub mod interp;
pub mod ir;
pub mod kinematics;
pub mod library;
pub mod link;
pub mod lower;
pub mod lsp;
pub mod parse;
pub mod output;
pub mod plot;
pub mod plan;
pub mod program;
pub mod rapid;
pub mod report;
pub mod sim;
pub mod span;
pub mod suggest;
pub mod sweep;
