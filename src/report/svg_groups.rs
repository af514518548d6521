//! Smaller SVG text for the same drawing. Plotters writes every shape with its full style (a
//! dashed line is one `<polyline>` per dash, each with its colour and width; a plot's markers
//! and grid lines likewise): consecutive shapes of one kind with the same style are written
//! inside one `<g>` that carries the style once. Only inherited properties move to the group
//! (`fill`, `stroke`, `stroke-width`); `opacity`, which a group would apply to the group as a
//! whole, stays on each shape, and `opacity="1"`, the default, is left out. The drawing is the
//! same shape for shape.

/// The shapes whose style is shared, with the attributes that place them.
const SHAPES: [(&str, &[&str]); 5] = [
    ("polyline", &["points"]),
    ("polygon", &["points"]),
    ("line", &["x1", "y1", "x2", "y2"]),
    ("circle", &["cx", "cy", "r"]),
    ("rect", &["x", "y", "width", "height"]),
];

/// Style properties a shape inherits from its group.
const INHERITED: [&str; 3] = ["fill", "stroke", "stroke-width"];

/// One self-closing shape: its tag, its inherited style and its own attributes (in order).
#[derive(Debug, PartialEq)]
struct Shape<'a> {
    tag: &'a str,
    style: Vec<(&'a str, &'a str)>,
    own: Vec<(&'a str, &'a str)>,
}

/// `<tag a="v" …/>` on one line, for the tags of [`SHAPES`]; `None` for anything else.
fn parse(line: &str) -> Option<Shape<'_>> {
    let body = line.strip_prefix('<')?.strip_suffix("/>")?;
    let (tag, mut rest) = body.split_once(' ')?;
    SHAPES.iter().find(|(t, _)| *t == tag)?;
    let (mut style, mut own) = (Vec::new(), Vec::new());
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            break;
        }
        let (name, after) = rest.split_once("=\"")?;
        let (value, after) = after.split_once('"')?;
        if name.is_empty() || name.contains([' ', '<', '>', '"']) {
            return None;
        }
        if INHERITED.contains(&name) {
            style.push((name, value));
        } else if !(name == "opacity" && value == "1") {
            own.push((name, value));
        }
        rest = after;
    }
    Some(Shape { tag, style, own })
}

fn attributes(out: &mut String, attrs: &[(&str, &str)]) {
    for (name, value) in attrs {
        out.push(' ');
        out.push_str(name);
        out.push_str("=\"");
        out.push_str(value);
        out.push('"');
    }
}

/// Write `shapes` (all of one tag and style): alone as it was (less `opacity="1"`), several
/// inside one `<g>` with their style.
fn flush(out: &mut String, shapes: &mut Vec<Shape<'_>>) {
    let grouped = shapes.len() > 1 && !shapes[0].style.is_empty();
    if grouped {
        out.push_str("<g");
        attributes(out, &shapes[0].style);
        out.push_str(">\n");
    }
    for s in shapes.drain(..) {
        out.push('<');
        out.push_str(s.tag);
        if !grouped {
            attributes(out, &s.style);
        }
        attributes(out, &s.own);
        out.push_str("/>\n");
    }
    if grouped {
        out.push_str("</g>\n");
    }
}

/// `svg` with its runs of same-styled shapes grouped (see the module doc); every other line as it was.
pub(super) fn group_shapes(svg: &str) -> String {
    let mut out = String::with_capacity(svg.len());
    let mut run: Vec<Shape<'_>> = Vec::new();
    for line in svg.lines() {
        match parse(line) {
            Some(shape) => {
                if run.first().is_some_and(|f| f.tag != shape.tag || f.style != shape.style) {
                    flush(&mut out, &mut run);
                }
                run.push(shape);
            }
            None => {
                flush(&mut out, &mut run);
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    flush(&mut out, &mut run);
    if !svg.ends_with('\n') {
        out.pop();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_of_one_style_share_a_group() {
        let svg = concat!(
            "<svg width=\"10\" height=\"10\">\n",
            "<rect x=\"0\" y=\"0\" width=\"10\" height=\"10\" opacity=\"1\" fill=\"#FFFFFF\" stroke=\"none\"/>\n",
            "<polyline fill=\"none\" opacity=\"1\" stroke=\"#5A5A5A\" stroke-width=\"1\" points=\"0,5 6,5 \"/>\n",
            "<polyline fill=\"none\" opacity=\"1\" stroke=\"#5A5A5A\" stroke-width=\"1\" points=\"11,5 17,5 \"/>\n",
            "<polyline fill=\"none\" opacity=\"1\" stroke=\"#1F77B4\" stroke-width=\"2\" points=\"0,1 9,9 \"/>\n",
            "<line opacity=\"0.2\" stroke=\"#000000\" stroke-width=\"1\" x1=\"1\" y1=\"9\" x2=\"1\" y2=\"0\"/>\n",
            "<line opacity=\"0.2\" stroke=\"#000000\" stroke-width=\"1\" x1=\"2\" y1=\"9\" x2=\"2\" y2=\"0\"/>\n",
            "<text x=\"5\" y=\"5\" opacity=\"1\" fill=\"#000000\">\n",
            "a &lt; b\n",
            "</text>\n",
            "<circle cx=\"3\" cy=\"4\" r=\"2\" opacity=\"1\" fill=\"none\" stroke=\"#1F77B4\" stroke-width=\"2\"/>\n",
            "<circle cx=\"5\" cy=\"4\" r=\"2\" opacity=\"1\" fill=\"none\" stroke=\"#1F77B4\" stroke-width=\"2\"/>\n",
            "</svg>\n",
        );
        let expected = concat!(
            "<svg width=\"10\" height=\"10\">\n",
            "<rect fill=\"#FFFFFF\" stroke=\"none\" x=\"0\" y=\"0\" width=\"10\" height=\"10\"/>\n",
            "<g fill=\"none\" stroke=\"#5A5A5A\" stroke-width=\"1\">\n",
            "<polyline points=\"0,5 6,5 \"/>\n",
            "<polyline points=\"11,5 17,5 \"/>\n",
            "</g>\n",
            "<polyline fill=\"none\" stroke=\"#1F77B4\" stroke-width=\"2\" points=\"0,1 9,9 \"/>\n",
            "<g stroke=\"#000000\" stroke-width=\"1\">\n",
            "<line opacity=\"0.2\" x1=\"1\" y1=\"9\" x2=\"1\" y2=\"0\"/>\n",
            "<line opacity=\"0.2\" x1=\"2\" y1=\"9\" x2=\"2\" y2=\"0\"/>\n",
            "</g>\n",
            "<text x=\"5\" y=\"5\" opacity=\"1\" fill=\"#000000\">\n",
            "a &lt; b\n",
            "</text>\n",
            "<g fill=\"none\" stroke=\"#1F77B4\" stroke-width=\"2\">\n",
            "<circle cx=\"3\" cy=\"4\" r=\"2\"/>\n",
            "<circle cx=\"5\" cy=\"4\" r=\"2\"/>\n",
            "</g>\n",
            "</svg>\n",
        );
        assert_eq!(group_shapes(svg), expected);
        assert!(group_shapes(svg).len() < svg.len());
    }

    #[test]
    fn anything_else_passes_unchanged() {
        for text in [
            "<svg width=\"3\" height=\"3\">\n</svg>",
            "<path d=\"M 0 0\" stroke=\"#000\"/>\n",
            "<circle cx=\"1\" broken/>\n",
            "<line stroke=\"#000\" x1=\"1\"",
            "",
        ] {
            assert_eq!(group_shapes(text), text);
        }
    }
}
