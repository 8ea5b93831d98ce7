//! `--set section.key=value`: one value of a scenario changed from the command line.

use super::ScenarioError;

/// One `--set PATH=VALUE` of the command line.
///
/// `PATH` is a dotted key path as in the file (`tank.lower_limit`, `controller.force.kp`),
/// where an array element is written `[i]` (`phases[0].duration`). `VALUE` is a TOML value
/// (`1e-4`, `true`, `[0.0, 0.0, -5.0]`, `"rigid"`); a bare word that is not one
/// (`rigid`) is taken as a string.
#[derive(Debug, Clone, PartialEq)]
pub struct Set {
    /// The argument as given (`tank.lower_limit=0.5`), for the summary and messages.
    pub raw: String,
    path: Vec<Segment>,
    value: toml::Value,
}

#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

impl Set {
    /// Parses `PATH=VALUE`.
    ///
    /// # Errors
    /// [`ScenarioError::SetSyntax`] naming the argument and what is wrong with it.
    pub fn parse(arg: &str) -> Result<Self, ScenarioError> {
        let bad = |message: &str| ScenarioError::SetSyntax {
            argument: arg.to_owned(),
            message: message.to_owned(),
        };
        let (path, value) = arg
            .split_once('=')
            .ok_or_else(|| bad("expected section.key=value"))?;
        let path = path.trim();
        if path.is_empty() {
            return Err(bad("the key path before `=` is empty"));
        }
        let mut segments = Vec::new();
        for part in path.split('.') {
            let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
            if key.is_empty()
                || !key
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(bad(&format!(
                    "`{part}` is not a key (letters, digits, '_' or '-', then optional [index])"
                )));
            }
            segments.push(Segment::Key(key.to_owned()));
            while !rest.is_empty() {
                let (index, tail) = rest
                    .split_once(']')
                    .ok_or_else(|| bad(&format!("`{part}`: `[` without `]`")))?;
                let i: usize = index
                    .parse()
                    .map_err(|_| bad(&format!("`{part}`: `[{index}]` is not an index")))?;
                segments.push(Segment::Index(i));
                rest = tail.strip_prefix('[').unwrap_or(tail);
                if !tail.is_empty() && !tail.starts_with('[') {
                    return Err(bad(&format!("`{part}`: text after `]`")));
                }
            }
        }
        let value = parse_value(value.trim()).map_err(|m| bad(&m))?;
        Ok(Self {
            raw: arg.to_owned(),
            path: segments,
            value,
        })
    }

    /// The key path as written in the file (`phases[0].duration`).
    pub fn path(&self) -> String {
        let mut s = String::new();
        for seg in &self.path {
            push(&mut s, seg);
        }
        s
    }
}

fn parse_value(text: &str) -> Result<toml::Value, String> {
    if text.is_empty() {
        return Err("the value after `=` is empty".into());
    }
    match format!("v = {text}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").ok_or_else(|| "no value".into()),
        // A bare word is a string; anything that looks like TOML must be valid TOML.
        Err(e) if text.starts_with(['[', '{', '"', '\'']) => Err(format!(
            "the value is not valid TOML: {}",
            e.message().trim()
        )),
        Err(_) => Ok(toml::Value::String(text.to_owned())),
    }
}

/// `FILE with --set a=1 --set b=2` (the name errors and summaries give the document).
pub fn describe(source_name: &str, sets: &[Set]) -> String {
    let list: Vec<String> = sets.iter().map(|s| format!("--set {}", s.raw)).collect();
    format!("{source_name} with {}", list.join(" "))
}

/// Applies `sets` to the document in order (a later one wins).
pub(crate) fn apply(
    table: &mut toml::Table,
    sets: &[Set],
    source_name: &str,
) -> Result<(), ScenarioError> {
    for s in sets {
        apply_one(table, s).map_err(|message| ScenarioError::Set {
            source_name: describe(source_name, std::slice::from_ref(s)),
            message,
        })?;
    }
    Ok(())
}

fn apply_one(table: &mut toml::Table, s: &Set) -> Result<(), String> {
    let Some((last, init)) = s.path.split_last() else {
        return Err("empty key path".into());
    };
    let mut here = Slot::Table(table);
    let mut walked = String::new();
    for seg in init {
        here = here.descend(seg, &mut walked)?;
    }
    here.put(last, s.value.clone(), &walked)
}

/// Where the walk down a key path stands: in a table or an array.
enum Slot<'a> {
    Table(&'a mut toml::Table),
    Array(&'a mut Vec<toml::Value>),
}

impl<'a> Slot<'a> {
    fn descend(self, seg: &Segment, walked: &mut String) -> Result<Slot<'a>, String> {
        let here = walked.clone();
        push(walked, seg);
        let next = match (self, seg) {
            (Slot::Table(t), Segment::Key(k)) => t
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            (Slot::Array(a), Segment::Index(i)) => {
                let n = a.len();
                a.get_mut(*i).ok_or_else(|| {
                    format!("{here} has {n} entries, there is no [{i}] (indices start at 0)")
                })?
            }
            (Slot::Table(_), Segment::Index(_)) => {
                return Err(format!("{here} is a table, not an array: no [index]"));
            }
            (Slot::Array(_), Segment::Key(_)) => {
                return Err(format!("{here} is an array: give an index, {here}[0]"));
            }
        };
        match next {
            toml::Value::Table(t) => Ok(Slot::Table(t)),
            toml::Value::Array(a) => Ok(Slot::Array(a)),
            other => Err(format!(
                "{walked} is a {}, it has no keys below it",
                other.type_str()
            )),
        }
    }

    fn put(self, seg: &Segment, value: toml::Value, walked: &str) -> Result<(), String> {
        match (self, seg) {
            (Slot::Table(t), Segment::Key(k)) => {
                t.insert(k.clone(), value);
                Ok(())
            }
            (Slot::Array(a), Segment::Index(i)) => {
                let n = a.len();
                let slot = a.get_mut(*i).ok_or_else(|| {
                    format!("{walked} has {n} entries, there is no [{i}] (indices start at 0)")
                })?;
                *slot = value;
                Ok(())
            }
            (Slot::Table(_), Segment::Index(_)) => {
                Err(format!("{walked} is a table, not an array: no [index]"))
            }
            (Slot::Array(_), Segment::Key(_)) => {
                Err(format!("{walked} is an array: give an index, {walked}[0]"))
            }
        }
    }
}

fn push(walked: &mut String, seg: &Segment) {
    match seg {
        Segment::Key(k) if walked.is_empty() => walked.push_str(k),
        Segment::Key(k) => {
            walked.push('.');
            walked.push_str(k);
        }
        Segment::Index(i) => walked.push_str(&format!("[{i}]")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().unwrap()
    }

    #[test]
    fn values_are_toml_and_bare_words_are_strings() {
        let s = Set::parse("tank.lower_limit=0.5").unwrap();
        assert_eq!(s.value, toml::Value::Float(0.5));
        assert_eq!(s.path(), "tank.lower_limit");
        let s = Set::parse("robot.joints=rigid").unwrap();
        assert_eq!(s.value, toml::Value::String("rigid".into()));
        let s = Set::parse("task.desired_force=[0.0, 0.0, -5.0]").unwrap();
        assert_eq!(s.value.as_array().map(Vec::len), Some(3));
        let s = Set::parse("phases[1].force=true").unwrap();
        assert_eq!(s.path(), "phases[1].force");
        assert_eq!(s.value, toml::Value::Boolean(true));
    }

    #[test]
    fn malformed_arguments_are_refused_with_the_reason() {
        for (arg, why) in [
            ("tank.lower_limit", "expected section.key=value"),
            ("=3", "key path before `=` is empty"),
            ("tank.lower_limit=", "value after `=` is empty"),
            ("tank..x=1", "is not a key"),
            ("phases[x].duration=1", "is not an index"),
            ("phases[0.duration=1", "without `]`"),
            ("task.desired_force=[1, 2", "not valid TOML"),
        ] {
            let e = Set::parse(arg).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains(arg), "{arg}: {e}");
        }
    }

    #[test]
    fn a_set_replaces_a_value_inside_tables_and_arrays() {
        let mut t = table("[tank]\nlower_limit = 1.0\n[[phases]]\nduration = 2.0\n");
        let sets = [
            Set::parse("tank.lower_limit=0.25").unwrap(),
            Set::parse("phases[0].duration=3").unwrap(),
            Set::parse("sensor.lowpass_hz=10.0").unwrap(),
        ];
        apply(&mut t, &sets, "x.toml").unwrap();
        assert_eq!(t["tank"]["lower_limit"].as_float(), Some(0.25));
        assert_eq!(t["phases"][0]["duration"].as_integer(), Some(3));
        assert_eq!(t["sensor"]["lowpass_hz"].as_float(), Some(10.0));
    }

    #[test]
    fn a_path_through_the_wrong_kind_of_value_names_it() {
        let mut t = table("name = \"a\"\n[[phases]]\nduration = 2.0\n");
        for (arg, why) in [
            (
                "phases[3].duration=1",
                "phases has 1 entries, there is no [3]",
            ),
            ("phases.duration=1", "phases is an array: give an index"),
            ("name.x=1", "name is a string"),
        ] {
            let e = apply(&mut t, &[Set::parse(arg).unwrap()], "x.toml")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(why) && e.contains("x.toml with --set"),
                "{arg}: {e}"
            );
        }
    }
}
