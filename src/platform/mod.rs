//! Machine details that change when memory arrives, never a value: the
//! huge-page allocator, the software prefetch hint and the memory
//! available to a run.
//!
//! Owns the process's global allocator and the prefetch instruction;
//! nothing here knows of grains or events.

pub mod huge_pages;
pub mod memory;
pub mod prefetch;
