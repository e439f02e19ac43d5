//! The memory the machine has for a run: `MemAvailable` (else
//! `MemTotal`) of `/proc/meminfo`, on Linux; unknown elsewhere.
//!
//! Owns reading that file; it knows nothing of what the memory is for.

/// Bytes of memory available to a new allocation, if the system says.
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    meminfo_bytes(&text, "MemAvailable:").or_else(|| meminfo_bytes(&text, "MemTotal:"))
}

/// The value of the `key` line of a `/proc/meminfo` text (in kB there),
/// bytes.
fn meminfo_bytes(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line[key.len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    kb.checked_mul(1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_available_memory_of_a_meminfo_text() {
        let text = "MemTotal:       16384 kB\nMemFree:  10 kB\nMemAvailable:    8192 kB\n";
        assert_eq!(meminfo_bytes(text, "MemAvailable:"), Some(8192 * 1024));
        assert_eq!(meminfo_bytes(text, "MemTotal:"), Some(16384 * 1024));
        assert_eq!(meminfo_bytes(text, "Swap:"), None);
    }
}
