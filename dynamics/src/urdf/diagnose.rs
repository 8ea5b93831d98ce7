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

/// Parses the document into its root element, or explains the first well-formedness error.
fn parse(text: &str) -> Result<Element, String> {
    let b = text.as_bytes();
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
            let line = line_of(text, i);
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
            let line = line_of(text, i);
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

#[cfg(test)]
mod tests {
    use super::diagnose;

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
