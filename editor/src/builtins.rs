//! The providers compiled into this build: the one list in `rpar-builtins`,
//! each plugin behind an editor feature of the same name (grouped by
//! `all-builtins`); nothing else in the editor names a provider crate's plugin.

pub use rpar_builtins::{add_builtins, builtin_plugins, builtin_registry};
