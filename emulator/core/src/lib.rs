//! machrt's functional core: the architectural state of every thread processor, sparse shared
//! memory, the interpreter and its soft-float unit, ELF loading, host services, and the
//! functional behaviour of the chips' stream unit (what `rt.fetch`, `rt.enq`, `rt.commit`,
//! `rt.emit`, `rt.sync` and `rt.accum` do). It never sees time: the timing models watch it
//! through [`exec::Observer`] and decide only when.

pub mod code;
pub mod elf;
pub mod exec;
pub mod fpu;
pub mod hart;
pub mod host;
pub mod memory;
pub mod prefetch;
pub mod stream;
pub mod trace;
