//! Machine details that change when memory arrives, never a value: the
//! huge-page allocator and the software prefetch hint.
//!
//! Owns the process's global allocator and the prefetch instruction;
//! nothing here knows of grains or events.

pub mod huge_pages;
pub mod prefetch;
