//! The evaluation order of a diagram: block outputs and Dirac resolutions, sorted so that
//! every value is computed before it is read; cycles are algebraic loops.

use crate::error::CoreError;

use super::composite::{Element, ElementKind, Export, Part};

/// One step of a diagram evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Step {
    /// Compute the outputs of part `0`.
    Output(usize),
    /// Compute the input of member `member` of element `element`.
    Resolve {
        /// The element.
        element: usize,
        /// The member.
        member: usize,
    },
}

/// The schedule and whether the diagram's exported outputs depend directly on its inputs.
pub(crate) struct Schedule {
    pub steps: Vec<Step>,
    pub feedthrough: bool,
}

/// The members whose outputs member `m` of `e` reads.
pub(crate) fn reads(e: &Element, m: usize) -> Vec<usize> {
    let n = e.members.len();
    match &e.kind {
        ElementKind::Feedback { .. } | ElementKind::TwoPort { .. } => vec![1 - m],
        ElementKind::Junction { determining, .. } => {
            if m == *determining {
                (0..n).filter(|&k| k != m).collect()
            } else {
                vec![*determining]
            }
        }
    }
}

pub(crate) fn build_schedule(
    parts: &[Part],
    elements: &[Element],
    exports: &[Export],
) -> Result<Schedule, CoreError> {
    // Node numbering: outputs first, then one node per element member.
    let np = parts.len();
    let mut member_node = Vec::with_capacity(elements.len());
    let mut nodes: Vec<Step> = (0..np).map(Step::Output).collect();
    for (ei, e) in elements.iter().enumerate() {
        let first = nodes.len();
        for m in 0..e.members.len() {
            nodes.push(Step::Resolve {
                element: ei,
                member: m,
            });
        }
        member_node.push(first);
    }
    // Which node resolves the input of (part, port); None for exported ports.
    let mut feeder = std::collections::HashMap::new();
    for (ei, e) in elements.iter().enumerate() {
        for (m, mem) in e.members.iter().enumerate() {
            feeder.insert((mem.part, mem.port), member_node[ei] + m);
        }
    }
    let exported: std::collections::HashSet<usize> = exports.iter().map(|x| x.part).collect();

    let n = nodes.len();
    let mut deps: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (pi, p) in parts.iter().enumerate() {
        let block = &p.block;
        if block.has_feedthrough() {
            for port in 0..block.ports().len() {
                if let Some(&node) = feeder.get(&(pi, port)) {
                    deps[pi].push(node);
                }
            }
        }
    }
    for (ei, e) in elements.iter().enumerate() {
        for m in 0..e.members.len() {
            for k in reads(e, m) {
                deps[member_node[ei] + m].push(e.members[k].part);
            }
        }
    }

    // Kahn's algorithm, stable in node order.
    let mut indeg: Vec<usize> = deps.iter().map(|d| d.len()).collect();
    let mut dependents: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, d) in deps.iter().enumerate() {
        for &j in d {
            dependents[j].push(i);
        }
    }
    let mut ready: std::collections::VecDeque<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while let Some(i) = ready.pop_front() {
        order.push(i);
        for &k in &dependents[i] {
            indeg[k] -= 1;
            if indeg[k] == 0 {
                ready.push_back(k);
            }
        }
    }
    if order.len() < n {
        return Err(CoreError::AlgebraicLoop {
            cycle: describe_cycle(&nodes, &deps, &indeg, parts, elements),
        });
    }

    // Feedthrough: outputs of exported parts reached from exported inputs.
    let mut tainted = vec![false; n];
    for &i in &order {
        tainted[i] = match nodes[i] {
            Step::Output(pi) => {
                let block = &parts[pi].block;
                block.has_feedthrough()
                    && (exported.contains(&pi) || deps[i].iter().any(|&d| tainted[d]))
            }
            Step::Resolve { .. } => deps[i].iter().any(|&d| tainted[d]),
        };
    }
    let feedthrough = exports.iter().any(|x| tainted[x.part]);
    Ok(Schedule {
        steps: order.into_iter().map(|i| nodes[i]).collect(),
        feedthrough,
    })
}

fn node_name(step: Step, parts: &[Part], elements: &[Element]) -> String {
    match step {
        Step::Output(p) => format!("`{}` (output)", parts[p].name),
        Step::Resolve { element, member } => {
            let mem = &elements[element].members[member];
            let part = &parts[mem.part];
            let port = &part.block.ports()[mem.port];
            format!(
                "`{}.{}` (input, via `{}`)",
                part.name, port.name, elements[element].name
            )
        }
    }
}

fn describe_cycle(
    nodes: &[Step],
    deps: &[Vec<usize>],
    indeg: &[usize],
    parts: &[Part],
    elements: &[Element],
) -> String {
    // Walk backwards along unresolved dependencies until a node repeats.
    let start = (0..nodes.len()).find(|&i| indeg[i] > 0).unwrap_or(0);
    let mut path = vec![start];
    let mut cur = start;
    loop {
        let next = deps[cur].iter().copied().find(|&d| indeg[d] > 0);
        let Some(next) = next else { break };
        if let Some(pos) = path.iter().position(|&p| p == next) {
            let cycle: Vec<String> = path[pos..]
                .iter()
                .rev()
                .map(|&i| node_name(nodes[i], parts, elements))
                .collect();
            return cycle.join(" -> ");
        }
        path.push(next);
        cur = next;
    }
    path.iter()
        .map(|&i| node_name(nodes[i], parts, elements))
        .collect::<Vec<_>>()
        .join(" -> ")
}
