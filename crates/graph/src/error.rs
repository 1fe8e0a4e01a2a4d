/// What can go wrong when building a visibility graph.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum GraphError {
    /// The graph would not fit in the memory allowed.
    #[error(
        "the visibility graph of {nodes} path nodes would need about {}, more than the {} allowed (raise --memory-limit, or find visibility on demand)",
        human_bytes(*needed_bytes),
        human_bytes(*max_bytes)
    )]
    TooBig {
        /// About how many bytes it would need (projected from the nodes done when it stopped).
        needed_bytes: usize,
        /// The bytes allowed.
        max_bytes: usize,
        /// Path nodes.
        nodes: usize,
    },
    /// A stored graph does not fit the path nodes it was loaded with.
    #[error("the stored visibility graph is damaged: {reason}")]
    Damaged {
        /// What does not fit.
        reason: String,
    },
}

/// A size for people: `1.5 GiB`, `12 MiB`, `800 KiB`, `512 bytes`.
///
/// ```
/// assert_eq!(viaplan_graph::human_bytes(3 << 29), "1.5 GiB");
/// ```
pub fn human_bytes(b: usize) -> String {
    let units = [("GiB", 1usize << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)];
    for (name, size) in units {
        if b >= size {
            let x = b as f64 / size as f64;
            return if x < 10.0 { format!("{x:.1} {name}") } else { format!("{x:.0} {name}") };
        }
    }
    format!("{b} bytes")
}
