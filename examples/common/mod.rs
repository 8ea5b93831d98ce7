//! What the examples share: printing their narration as they run.

/// Prints a step's narration as the example reaches it, wrapped at 90
/// columns.
pub fn narrate(text: &str) {
    let mut line = String::new();
    println!();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + 1 + word.len() > 90 {
            println!("{line}");
            line.clear();
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    println!("{line}");
}
