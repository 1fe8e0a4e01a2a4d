use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong while reading, validating or writing a map.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The text is not valid JSON.
    #[error("{}not valid JSON at line {line}, column {column}: {message}", prefix(path))]
    Syntax {
        /// The file, when the text came from one.
        path: Option<PathBuf>,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// The text is JSON (or a grid) but describes an unusable map; every problem found is listed.
    #[error("{}{} problem{} in the map:\n{}", prefix(path), problems.len(), if problems.len() == 1 { "" } else { "s" }, list(problems))]
    Invalid {
        /// The file, when the text came from one.
        path: Option<PathBuf>,
        /// All problems, in document order.
        problems: Vec<Problem>,
    },
}

impl MapError {
    /// Attaches the file name to an error that came from parsing text.
    pub fn in_file(self, file: impl Into<PathBuf>) -> Self {
        let file = Some(file.into());
        match self {
            MapError::Syntax { line, column, message, .. } => MapError::Syntax { path: file, line, column, message },
            MapError::Invalid { problems, .. } => MapError::Invalid { path: file, problems },
            other => other,
        }
    }

    /// The problems of an [`MapError::Invalid`] error (empty for other kinds).
    pub fn problems(&self) -> &[Problem] {
        match self {
            MapError::Invalid { problems, .. } => problems,
            _ => &[],
        }
    }
}

fn prefix(path: &Option<PathBuf>) -> String {
    path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default()
}

fn list(problems: &[Problem]) -> String {
    let mut s = String::new();
    for (i, p) in problems.iter().enumerate() {
        if i > 0 {
            s.push('\n');
        }
        s.push_str("  ");
        s.push_str(&p.to_string());
    }
    s
}

/// One problem found in a map, with where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Where: `obstacle 12, vertex 3`, `boundary`, `query 0, start`, `road 4`, `line 7` …
    pub at: String,
    /// What is wrong, in lower case.
    pub what: String,
}

impl Problem {
    pub(crate) fn new(at: impl Into<String>, what: impl Into<String>) -> Self {
        Problem { at: at.into(), what: what.into() }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.at.is_empty() { write!(f, "{}", self.what) } else { write!(f, "{}: {}", self.at, self.what) }
    }
}
