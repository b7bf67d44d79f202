//! Pre-detected correspondences: a CSV with the header `view,X,Y,Z,u,v` (object point in any
//! unit, image point in pixels, one row per point, one file per camera).
//!
//! Guarantees: [`parse`] returns views in ascending `view` order with every row's numbers
//! finite, or an error naming the file, the line and what is wrong; it never panics.

use crate::mono::View;
use std::collections::BTreeMap;
use std::path::Path;

/// The required header.
pub const HEADER: &str = "view,X,Y,Z,u,v";

/// Parses correspondence CSV text; `path` names the source in errors. Returns `(view id, view)`
/// pairs in ascending id order.
pub fn parse(text: &str, path: &Path) -> Result<Vec<(u64, View)>, String> {
    let p = path.display();
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, head)) = lines.next() else {
        return Err(format!("{p}: empty file, expected the header {HEADER}"));
    };
    let cols: Vec<String> = head.split(',').map(|c| c.trim().to_string()).collect();
    if cols.join(",") != HEADER {
        return Err(format!(
            "{p}:1: header is {:?}, expected {HEADER}",
            head.trim()
        ));
    }
    let mut views: BTreeMap<u64, View> = BTreeMap::new();
    for (i, line) in lines {
        let n = i + 1;
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 6 {
            return Err(format!(
                "{p}:{n}: {} fields, expected 6 ({HEADER})",
                f.len()
            ));
        }
        let view: u64 = f[0]
            .parse()
            .map_err(|_| format!("{p}:{n}: view {:?} is not a non-negative integer", f[0]))?;
        let mut v = [0.0f64; 5];
        for (k, name) in ["X", "Y", "Z", "u", "v"].iter().enumerate() {
            let x: f64 = f[k + 1]
                .parse()
                .map_err(|_| format!("{p}:{n}: {name} {:?} is not a number", f[k + 1]))?;
            if !x.is_finite() {
                return Err(format!("{p}:{n}: {name} is not finite"));
            }
            v[k] = x;
        }
        let e = views.entry(view).or_insert_with(|| View {
            name: format!("view {view}"),
            object: Vec::new(),
            image: Vec::new(),
        });
        e.object.push([v[0], v[1], v[2]]);
        e.image.push([v[3], v[4]]);
    }
    if views.is_empty() {
        return Err(format!("{p}: no points after the header"));
    }
    Ok(views.into_iter().collect())
}

/// Reads and parses a correspondence CSV file.
pub fn load(path: &Path) -> Result<Vec<(u64, View)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse(&text, path)
}

/// Writes views as correspondence CSV text (view ids `0..`).
pub fn to_csv(views: &[View]) -> String {
    let mut s = format!("{HEADER}\n");
    for (i, v) in views.iter().enumerate() {
        for (o, q) in v.object.iter().zip(&v.image) {
            s.push_str(&format!(
                "{i},{},{},{},{},{}\n",
                o[0], o[1], o[2], q[0], q[1]
            ));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_round_trips() {
        let t = "view,X,Y,Z,u,v\n1,0,0,0,10.5,20\n0,30,0,0,1,2\n1,30,0,0,3,4\n";
        let v = parse(t, Path::new("a.csv")).unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(v[0].0, 0);
        assert_eq!(v[1].1.image, vec![[10.5, 20.0], [3.0, 4.0]]);
        let views: Vec<View> = v.into_iter().map(|(_, v)| v).collect();
        let back = parse(&to_csv(&views), Path::new("b.csv")).unwrap();
        assert_eq!(back[1].1.object, views[1].object);
    }

    #[test]
    fn malformed_csv_names_file_line_and_problem() {
        let cases = [
            ("", "empty"),
            ("view,X,Y,u,v\n", "header"),
            ("view,X,Y,Z,u,v\n0,1,2,3,4\n", "a.csv:2: 5 fields"),
            ("view,X,Y,Z,u,v\n0,1,2,x,4,5\n", "a.csv:2: Z \"x\""),
            ("view,X,Y,Z,u,v\n-1,1,2,0,4,5\n", "view \"-1\""),
            ("view,X,Y,Z,u,v\n0,1,2,0,inf,5\n", "u is not finite"),
            ("view,X,Y,Z,u,v\n", "no points"),
        ];
        for (t, want) in cases {
            let e = parse(t, Path::new("a.csv")).unwrap_err();
            assert!(
                e.starts_with("a.csv") && e.contains(want),
                "{e} (wanted {want})"
            );
        }
    }
}
