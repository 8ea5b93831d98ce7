//! A small XML scanner used only to explain why a URDF failed to parse: it names the element
//! and line at fault (`line 4: <joint name="j1"> has no <parent link=...>`), where the
//! underlying parser's messages ("missing field `parent`") do not.

/// An XML element with its attributes, children and line.
#[derive(Debug)]
struct Element {
    name: String,
    attributes: Vec<(String, String)>,
    children: Vec<Element>,
    line: usize,
}

impl Element {
    fn attribute(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    fn describe(&self) -> String {
        match self.attribute("name") {
            Some(n) => format!("<{} name=\"{n}\">", self.name),
            None => format!("<{}>", self.name),
        }
    }
}

fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Line numbers of increasing positions, counted on from the last one asked (linear in the
/// document, where counting from the start for each element is quadratic).
struct Lines {
    pos: usize,
    line: usize,
}

impl Lines {
    fn at(&mut self, text: &str, pos: usize) -> usize {
        let pos = pos.min(text.len());
        if pos < self.pos {
            self.pos = 0;
            self.line = 1;
        }
        self.line += text.as_bytes()[self.pos..pos]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.pos = pos;
        self.line
    }
}

/// The deepest nesting of elements accepted (a URDF needs about 6: robot, link, visual,
/// geometry, mesh; vendor blocks a few more). The XML parser under `urdf-rs` recurses per
/// level and takes quadratic time in the depth: 16,000 levels overflow its stack.
pub(super) const MAX_DEPTH: usize = 64;

/// Refuses a document nested deeper than [`MAX_DEPTH`] or with more than [`MAX_LINKS`]
/// links, before the XML parser sees it (this scanner is linear in the document).
pub(super) fn too_large(text: &str) -> Option<String> {
    match parse(text) {
        Err(m) if m.contains(DEEP) => Some(m),
        Err(_) => None,
        Ok(root) => {
            let links = root.children.iter().filter(|e| e.name == "link").count();
            (links > MAX_LINKS).then(|| {
                format!(
                    "{links} <link> elements, more than the {MAX_LINKS} a robot description may have"
                )
            })
        }
    }
}

/// The most links a description may have (humanoids have about 50; a chain of 20,000 links
/// would overflow the stack of the tree's depth-first construction).
pub(super) const MAX_LINKS: usize = 1000;

/// The words of the depth refusal.
const DEEP: &str = "levels deep, more than the";

/// Parses the document into its root element, or explains the first well-formedness error.
fn parse(text: &str) -> Result<Element, String> {
    let b = text.as_bytes();
    let mut lines = Lines { pos: 0, line: 1 };
    let mut i = 0;
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    let skip_to = |from: usize, end: &str, what: &str| -> Result<usize, String> {
        text[from..]
            .find(end)
            .map(|k| from + k + end.len())
            .ok_or_else(|| format!("line {}: unterminated {what}", line_of(text, from)))
    };
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        if rest.starts_with("<!--") {
            i = skip_to(i, "-->", "comment")?;
        } else if rest.starts_with("<?") {
            i = skip_to(i, "?>", "processing instruction")?;
        } else if rest.starts_with("<![CDATA[") {
            i = skip_to(i, "]]>", "CDATA section")?;
        } else if rest.starts_with("<!") {
            i = skip_to(i, ">", "declaration")?;
        } else if let Some(close) = rest.strip_prefix("</") {
            let end = close
                .find('>')
                .ok_or_else(|| format!("line {}: unterminated closing tag", line_of(text, i)))?;
            let name = close[..end].trim();
            let line = lines.at(text, i);
            let Some(open) = stack.pop() else {
                return Err(format!("line {line}: </{name}> closes nothing"));
            };
            if open.name != name {
                return Err(format!(
                    "line {line}: </{name}> does not close {} opened at line {} (not properly nested)",
                    open.describe(),
                    open.line
                ));
            }
            match stack.last_mut() {
                Some(parent) => parent.children.push(open),
                None => root = Some(open),
            }
            i += 2 + end + 1;
        } else {
            let line = lines.at(text, i);
            let mut j = i + 1;
            while j < b.len() && !b[j].is_ascii_whitespace() && b[j] != b'>' && b[j] != b'/' {
                j += 1;
            }
            let name = text[i + 1..j].to_owned();
            if name.is_empty() {
                return Err(format!("line {line}: `<` not followed by an element name"));
            }
            let mut attributes = Vec::new();
            let self_closing;
            loop {
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j >= b.len() {
                    return Err(format!("line {line}: <{name}> tag is never terminated"));
                }
                if b[j] == b'>' {
                    self_closing = false;
                    j += 1;
                    break;
                }
                if text[j..].starts_with("/>") {
                    self_closing = true;
                    j += 2;
                    break;
                }
                let k0 = j;
                while j < b.len() && b[j] != b'=' && !b[j].is_ascii_whitespace() && b[j] != b'>' {
                    j += 1;
                }
                let key = text[k0..j].to_owned();
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j >= b.len() || b[j] != b'=' {
                    return Err(format!(
                        "line {line}: attribute `{key}` of <{name}> has no value"
                    ));
                }
                j += 1;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                let quote = b.get(j).copied().unwrap_or(0);
                if quote != b'"' && quote != b'\'' {
                    return Err(format!(
                        "line {line}: attribute `{key}` of <{name}> is not quoted"
                    ));
                }
                let v0 = j + 1;
                let v_end = text[v0..].find(quote as char).ok_or_else(|| {
                    format!("line {line}: attribute `{key}` of <{name}> is never closed")
                })?;
                attributes.push((key, text[v0..v0 + v_end].to_owned()));
                j = v0 + v_end + 1;
            }
            let element = Element {
                name,
                attributes,
                children: Vec::new(),
                line,
            };
            if stack.len() >= MAX_DEPTH {
                return Err(format!(
                    "line {line}: <{}> is {} {DEEP} {MAX_DEPTH} a robot description may nest",
                    element.name,
                    stack.len() + 1
                ));
            }
            if self_closing {
                match stack.last_mut() {
                    Some(parent) => parent.children.push(element),
                    None => root = Some(element),
                }
            } else {
                stack.push(element);
            }
            i = j;
        }
    }
    if let Some(open) = stack.pop() {
        return Err(format!(
            "{} opened at line {} is never closed",
            open.describe(),
            open.line
        ));
    }
    root.ok_or_else(|| "the document has no root element".to_owned())
}

fn numbers(e: &Element, attr: &str, count: usize) -> Result<(), String> {
    let Some(v) = e.attribute(attr) else {
        return Ok(());
    };
    let parsed: Vec<Option<f64>> = v
        .split_whitespace()
        .map(|x| x.parse::<f64>().ok())
        .collect();
    if parsed.len() != count || parsed.iter().any(Option::is_none) {
        return Err(format!(
            "line {}: <{} {attr}=\"{v}\">: expected {count} number{}",
            e.line,
            e.name,
            if count == 1 { "" } else { "s" }
        ));
    }
    Ok(())
}

fn check_origin(owner: &Element, e: &Element) -> Result<(), String> {
    numbers(e, "xyz", 3)
        .and_then(|_| numbers(e, "rpy", 3))
        .map_err(|m| format!("{m} in {}", owner.describe()))
}

fn check_link(link: &Element) -> Result<(), String> {
    let at = |m: String| format!("line {}: {} {m}", link.line, link.describe());
    if link.attribute("name").is_none() {
        return Err(format!("line {}: <link> has no name", link.line));
    }
    if let Some(inertial) = link.child("inertial") {
        if let Some(o) = inertial.child("origin") {
            check_origin(link, o)?;
        }
        match inertial.child("mass") {
            None => return Err(at("has an <inertial> without <mass value=...>".to_owned())),
            Some(m) if m.attribute("value").is_none() => {
                return Err(at("has <mass> without a value".to_owned()));
            }
            Some(m) => numbers(m, "value", 1).map_err(|e| format!("{e} in {}", link.describe()))?,
        }
        let Some(i) = inertial.child("inertia") else {
            return Err(at("has an <inertial> without <inertia>".to_owned()));
        };
        for k in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
            if i.attribute(k).is_none() {
                return Err(at(format!("has <inertia> without `{k}`")));
            }
            numbers(i, k, 1).map_err(|e| format!("{e} in {}", link.describe()))?;
        }
    }
    Ok(())
}

fn check_joint(joint: &Element) -> Result<(), String> {
    let at = |m: String| format!("line {}: {} {m}", joint.line, joint.describe());
    if joint.attribute("name").is_none() {
        return Err(format!("line {}: <joint> has no name", joint.line));
    }
    let Some(kind) = joint.attribute("type") else {
        return Err(at("has no type".to_owned()));
    };
    const KINDS: [&str; 7] = [
        "revolute",
        "continuous",
        "prismatic",
        "fixed",
        "floating",
        "planar",
        "spherical",
    ];
    if !KINDS.contains(&kind) {
        return Err(at(format!("has unknown type `{kind}`")));
    }
    for role in ["parent", "child"] {
        match joint.child(role) {
            None => return Err(at(format!("has no <{role} link=...>"))),
            Some(e) if e.attribute("link").is_none() => {
                return Err(at(format!("has <{role}> without a link")));
            }
            Some(_) => {}
        }
    }
    if let Some(o) = joint.child("origin") {
        check_origin(joint, o)?;
    }
    if let Some(a) = joint.child("axis") {
        numbers(a, "xyz", 3).map_err(|e| format!("{e} in {}", joint.describe()))?;
    }
    if (kind == "revolute" || kind == "prismatic") && joint.child("limit").is_none() {
        return Err(at(format!(
            "is {kind} but has no <limit> (required by the URDF specification)"
        )));
    }
    if let Some(l) = joint.child("limit") {
        for k in ["lower", "upper", "effort", "velocity"] {
            numbers(l, k, 1).map_err(|e| format!("{e} in {}", joint.describe()))?;
        }
    }
    Ok(())
}

/// Explains a URDF document's first problem, naming the element and line, if this scanner
/// finds one.
pub(super) fn diagnose(text: &str) -> Option<String> {
    let root = match parse(text) {
        Ok(r) => r,
        Err(e) => return Some(e),
    };
    if root.name != "robot" {
        return Some(format!(
            "line {}: the root element is <{}>, expected <robot>",
            root.line, root.name
        ));
    }
    for e in &root.children {
        let r = match e.name.as_str() {
            "link" => check_link(e),
            "joint" => check_joint(e),
            _ => Ok(()),
        };
        if let Err(m) = r {
            return Some(m);
        }
    }
    None
}

/// Attributes that hold names or paths, not numbers.
const TEXT_ATTRIBUTES: [&str; 5] = ["name", "link", "filename", "type", "joint"];

/// Every number in `e` and below it (attributes other than names and paths) must be finite.
fn finite_numbers(owner: &Element, e: &Element) -> Result<(), String> {
    for (key, value) in &e.attributes {
        if TEXT_ATTRIBUTES.contains(&key.as_str()) {
            continue;
        }
        for token in value.split_whitespace() {
            if let Ok(x) = token.parse::<f64>()
                && !x.is_finite()
            {
                return Err(format!(
                    "line {}: <{} {key}=\"{value}\"> in {} is not finite (`{token}`): every \
                     number of a robot description must be",
                    e.line,
                    e.name,
                    owner.describe()
                ));
            }
        }
    }
    e.children.iter().try_for_each(|c| finite_numbers(owner, c))
}

fn number(e: &Element, key: &str) -> f64 {
    e.attribute(key)
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(0.0)
}

/// Eigenvalues of the symmetric 3×3 matrix `a` (row-major), ascending: the closed form of
/// Smith (1961), "Eigenvalues of a symmetric 3 × 3 matrix", Comm. ACM 4(4), p. 168.
fn symmetric_eigenvalues(a: [[f64; 3]; 3]) -> [f64; 3] {
    let p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    if p1 == 0.0 {
        let mut d = [a[0][0], a[1][1], a[2][2]];
        d.sort_by(f64::total_cmp);
        return d;
    }
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let mut b = a;
    for (i, row) in b.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (a[i][j] - if i == j { q } else { 0.0 }) / p;
        }
    }
    let det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let l1 = q + 2.0 * p * phi.cos();
    let l3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let l2 = 3.0 * q - l1 - l3;
    let mut l = [l1, l2, l3];
    l.sort_by(f64::total_cmp);
    l
}

/// A link's `<inertial>`: a mass `m ≥ 0`; with `m > 0` a rotational inertia about the centre
/// of mass that is positive definite with principal moments satisfying the triangle
/// inequality `I₁ + I₂ ≥ I₃` (any rigid body's do: `I₁ + I₂ − I₃ = 2∫z² dm ≥ 0` in principal
/// axes; Featherstone, *Rigid Body Dynamics Algorithms*, 2008, Sec. 2.13), up to `1e-9` of
/// the trace for round-off in the file's digits. A massless link (or a point mass) writes all
/// six moments zero.
fn physical_inertia(link: &Element) -> Result<(), String> {
    let Some(inertial) = link.child("inertial") else {
        return Ok(());
    };
    let at = |e: &Element, m: String| format!("line {}: {} {m}", e.line, link.describe());
    if let Some(m) = inertial.child("mass") {
        let mass = number(m, "value");
        if mass < 0.0 {
            return Err(at(m, format!("has a negative mass ({mass} kg)")));
        }
    }
    let Some(i) = inertial.child("inertia") else {
        return Ok(());
    };
    let [xx, xy, xz, yy, yz, zz] = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"].map(|k| number(i, k));
    if [xx, xy, xz, yy, yz, zz].iter().all(|v| *v == 0.0) {
        return Ok(());
    }
    let l = symmetric_eigenvalues([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]);
    let trace = xx + yy + zz;
    if l[0] <= 0.0 {
        return Err(at(
            i,
            format!(
                "has an <inertia> that is not positive definite: principal moments \
                 {:.6e}, {:.6e}, {:.6e} kg·m² (each must be > 0; all six zero for a massless \
                 link)",
                l[0], l[1], l[2]
            ),
        ));
    }
    if l[0] + l[1] < l[2] - 1e-9 * trace {
        return Err(at(
            i,
            format!(
                "has an <inertia> no rigid body has: principal moments {:.6e} + {:.6e} < \
                 {:.6e} kg·m² (the triangle inequality I1 + I2 >= I3 fails)",
                l[0], l[1], l[2]
            ),
        ));
    }
    Ok(())
}

/// After a successful parse: the first number that is not finite, or the first inertia no
/// rigid body has, named by its link or joint and line (see [`physical_inertia`]).
pub(super) fn physical(text: &str) -> Option<String> {
    let root = parse(text).ok()?;
    for e in &root.children {
        if !matches!(e.name.as_str(), "link" | "joint") {
            continue;
        }
        let r = finite_numbers(e, e).and_then(|()| {
            if e.name == "link" {
                physical_inertia(e)
            } else {
                Ok(())
            }
        });
        if let Err(m) = r {
            return Some(m);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::{diagnose, physical, symmetric_eigenvalues};

    fn link(inertia: &str) -> String {
        format!(
            "<robot name=\"x\">\n<link name=\"a\">\n<inertial><mass value=\"1\"/>\n<inertia {inertia}/>\n</inertial></link>\n</robot>"
        )
    }

    #[test]
    fn a_document_nested_too_deep_is_refused_before_the_xml_parser() {
        let d = 65;
        let doc = format!(
            "<robot name=\"x\">{}{}</robot>",
            "<a>".repeat(d),
            "</a>".repeat(d)
        );
        let e = super::too_large(&doc).unwrap();
        assert!(e.contains("65 levels deep, more than the 64"), "{e}");
        let ok = format!(
            "<robot name=\"x\">{}{}</robot>",
            "<a>".repeat(60),
            "</a>".repeat(60)
        );
        assert_eq!(super::too_large(&ok), None);
    }

    #[test]
    fn eigenvalues_match_a_rotated_diagonal_tensor() {
        // diag(1, 2, 4) rotated by 30 degrees about z: R D Rᵀ by hand.
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let a = [
            [c * c + 2.0 * s * s, (1.0 - 2.0) * c * s, 0.0],
            [(1.0 - 2.0) * c * s, s * s + 2.0 * c * c, 0.0],
            [0.0, 0.0, 4.0],
        ];
        let l = symmetric_eigenvalues(a);
        for (x, want) in l.iter().zip([1.0, 2.0, 4.0]) {
            assert!((x - want).abs() < 1e-12, "{l:?}");
        }
    }

    #[test]
    fn non_finite_numbers_and_unphysical_inertias_name_the_link_and_line() {
        let ok = "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"";
        assert_eq!(physical(&link(ok)), None);
        let zero = "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"";
        assert_eq!(physical(&link(zero)), None);
        let neg = ok.replacen("0.01", "-0.01", 1);
        let e = physical(&link(&neg)).unwrap();
        assert!(
            e.starts_with(
                "line 4: <link name=\"a\"> has an <inertia> that is not positive definite"
            ),
            "{e}"
        );
        // Positive diagonal, yet not positive definite (a large product of inertia).
        let off = ok.replacen("ixy=\"0\"", "ixy=\"0.02\"", 1);
        assert!(
            physical(&link(&off))
                .unwrap()
                .contains("not positive definite")
        );
        let thin = "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.03\"";
        let e = physical(&link(thin)).unwrap();
        assert!(
            e.contains("triangle inequality") && e.starts_with("line 4:"),
            "{e}"
        );
        // A rod: I1 + I2 = I3 exactly is a body (a flat plate), allowed.
        let plate = "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.02\"";
        assert_eq!(physical(&link(plate)), None);
        let nan = ok.replacen("0.01", "nan", 1);
        let e = physical(&link(&nan)).unwrap();
        assert!(
            e.starts_with("line 4: <inertia ixx=\"nan\">") && e.contains("not finite"),
            "{e}"
        );
        let j = "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>\n<origin xyz=\"0 inf 0\"/></joint></robot>";
        let e = physical(j).unwrap();
        assert!(
            e.starts_with("line 3: <origin xyz=\"0 inf 0\"> in <joint name=\"j\">"),
            "{e}"
        );
        let mass = link(ok).replace("value=\"1\"", "value=\"-2\"");
        assert!(physical(&mass).unwrap().contains("negative mass"));
    }

    #[test]
    fn names_the_element_at_fault() {
        let d = diagnose("<robot name=\"x\">\n<link name=\"a\">\n</robot>").unwrap();
        assert!(
            d.contains("line 3: </robot> does not close <link name=\"a\"> opened at line 2"),
            "{d}"
        );
        let d = diagnose("<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/>\n<joint name=\"j1\" type=\"fixed\"><child link=\"b\"/></joint></robot>").unwrap();
        assert_eq!(d, "line 2: <joint name=\"j1\"> has no <parent link=...>");
        let d = diagnose("<robot name=\"x\"><link name=\"a\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" izz=\"1\"/></inertial></link></robot>").unwrap();
        assert!(
            d.contains("<link name=\"a\"> has <inertia> without `iyz`"),
            "{d}"
        );
        let d = diagnose("<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 1\"/><limit effort=\"1\" velocity=\"1\"/></joint></robot>").unwrap();
        assert!(
            d.contains("<axis xyz=\"0 1\">: expected 3 numbers in <joint name=\"j\">"),
            "{d}"
        );
        assert!(
            diagnose(
                "<?xml version=\"1.0\"?><!-- c --><robot name=\"ok\"><link name=\"a\"/></robot>"
            )
            .is_none()
        );
    }
}
