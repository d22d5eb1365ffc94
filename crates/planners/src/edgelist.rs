//! Plain weighted graphs from an edge list: a CSV file with the header `u,v,length` and one
//! undirected edge per line. Node ids are non-negative integers (any labels, not
//! necessarily dense); lines starting with `#` and blank lines are skipped.

use std::collections::BTreeMap;

use crate::error::{PlanError, Result};
use crate::graph::{Edge, Graph};

/// A graph read from an edge list with its node labels.
#[derive(Debug, Clone)]
pub struct LabelledGraph {
    /// The graph on dense node indices.
    pub graph: Graph,
    /// Label (the id in the file) of each dense node, ascending.
    pub labels: Vec<u64>,
}

impl LabelledGraph {
    /// The dense index of a label.
    pub fn node(&self, label: u64) -> Option<usize> {
        self.labels.binary_search(&label).ok()
    }
}

/// Largest edge list accepted (edges).
pub const MAX_EDGES: usize = 50_000_000;

/// Parses an edge list; `source` names the file in errors, which give the line number.
pub fn parse_edge_list(text: &str, source: &str) -> Result<LabelledGraph> {
    let bad =
        |line: usize, msg: String| PlanError::InvalidGraph(format!("{source} line {line}: {msg}"));
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((hl, header)) = lines.next() else {
        return Err(PlanError::InvalidGraph(format!(
            "{source}: empty; an edge list has the header `u,v,length` and one edge per line"
        )));
    };
    let cols: Vec<String> = header
        .split(',')
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    let find = |name: &str| cols.iter().position(|c| c == name);
    let (Some(iu), Some(iv), Some(il)) = (find("u"), find("v"), find("length")) else {
        return Err(bad(
            hl,
            format!("header `{header}` lacks one of the columns u, v, length"),
        ));
    };
    let mut raw: Vec<(u64, u64, f64, usize)> = Vec::new();
    for (ln, line) in lines {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != cols.len() {
            return Err(bad(
                ln,
                format!("{} fields, the header has {}", f.len(), cols.len()),
            ));
        }
        let id = |k: usize, name: &str| {
            f[k].parse::<u64>().map_err(|_| {
                bad(
                    ln,
                    format!(
                        "{name} `{}` is not a node id (a non-negative integer)",
                        f[k]
                    ),
                )
            })
        };
        let (u, v) = (id(iu, "u")?, id(iv, "v")?);
        let len: f64 = f[il]
            .parse()
            .map_err(|_| bad(ln, format!("length `{}` is not a number", f[il])))?;
        if !(len > 0.0) || !len.is_finite() {
            return Err(bad(ln, format!("length {len} must be finite and > 0")));
        }
        if u == v {
            return Err(bad(ln, format!("edge {u} - {v} is a self-loop")));
        }
        if raw.len() >= MAX_EDGES {
            return Err(bad(ln, format!("more than {MAX_EDGES} edges")));
        }
        raw.push((u, v, len, ln));
    }
    if raw.is_empty() {
        return Err(PlanError::InvalidGraph(format!(
            "{source}: no edges after the header"
        )));
    }
    let mut labels: Vec<u64> = raw.iter().flat_map(|e| [e.0, e.1]).collect();
    labels.sort_unstable();
    labels.dedup();
    let idx = |l: u64| labels.binary_search(&l).expect("label collected") as u32;
    let mut seen: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    let mut edges = Vec::with_capacity(raw.len());
    for &(u, v, len, ln) in &raw {
        let (a, b) = (idx(u), idx(v));
        if let Some(first) = seen.insert((a.min(b), a.max(b)), ln) {
            return Err(bad(ln, format!("edge {u} - {v} repeats line {first}")));
        }
        edges.push(Edge { a, b, len });
    }
    let graph = Graph::new(labels.len(), edges, None)?;
    Ok(LabelledGraph { graph, labels })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_mapped_to_dense_nodes() {
        let g = parse_edge_list("u,v,length\n10,20,1.5\n# note\n20,7,2\n", "e.csv").expect("ok");
        assert_eq!(g.labels, vec![7, 10, 20]);
        assert_eq!(g.graph.edge_count(), 2);
        assert_eq!(g.node(20), Some(2));
        assert_eq!(g.node(3), None);
    }

    #[test]
    fn malformed_lists_name_the_line() {
        let cases = [
            ("", "empty"),
            ("a,b,c\n1,2,3\n", "lacks one of the columns"),
            ("u,v,length\n", "no edges"),
            ("u,v,length\n1,2\n", "line 2: 2 fields"),
            ("u,v,length\n1,x,2\n", "line 2: v `x` is not a node id"),
            ("u,v,length\n1,-2,2\n", "not a node id"),
            ("u,v,length\n1,2,abc\n", "not a number"),
            ("u,v,length\n1,2,-1\n", "finite and > 0"),
            ("u,v,length\n1,2,inf\n", "finite and > 0"),
            ("u,v,length\n3,3,1\n", "self-loop"),
            (
                "u,v,length\n1,2,1\n2,1,3\n",
                "line 3: edge 2 - 1 repeats line 2",
            ),
        ];
        for (text, want) in cases {
            let err = parse_edge_list(text, "e.csv").expect_err(want).to_string();
            assert!(err.contains(want), "{text:?}: {err}");
        }
    }
}
