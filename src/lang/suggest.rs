//! "did you mean …?": the nearest candidate by edit distance.

/// Levenshtein distance over characters (case differences count half, rounded down, so
/// `firstorder` is close to `FirstOrder`).
pub fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    // Costs doubled so that a case-only difference costs 1.
    let mut prev: Vec<usize> = (0..=b.len()).map(|j| 2 * j).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = 2 * i;
        for j in 1..=b.len() {
            let sub = if a[i - 1] == b[j - 1] {
                0
            } else if a[i - 1].eq_ignore_ascii_case(&b[j - 1]) {
                1
            } else {
                2
            };
            cur[j] = (prev[j - 1] + sub).min(prev[j] + 2).min(cur[j - 1] + 2);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()] / 2
}

/// The candidate nearest to `name`, if it is near enough to be a plausible typo.
/// For dotted class names the last segment alone is also compared, so that
/// `FirstOrder` suggests `Blocks.Continuous.FirstOrder`.
pub fn nearest<'a, I>(name: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = &'a str>,
{
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        if c == name {
            continue;
        }
        let mut d = distance(name, c);
        if let Some(last) = c.rsplit('.').next() {
            if last != c {
                let name_last = name.rsplit('.').next().unwrap_or(name);
                d = d.min(distance(name_last, last) + usize::from(name_last != name));
            }
        }
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    let (d, c) = best?;
    let limit = (name.chars().count().max(3) / 3).max(1) + 1;
    (d <= limit).then(|| c.to_string())
}

/// "did you mean `x`?" for [`nearest`].
pub fn did_you_mean<'a, I>(name: &str, candidates: I) -> Option<String>
where
    I: IntoIterator<Item = &'a str>,
{
    nearest(name, candidates).map(|c| format!("did you mean `{c}`?"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_plausible_typos_only() {
        assert_eq!(distance("kitten", "sitting"), 3);
        assert_eq!(
            nearest("rotr", ["rotor", "sensor"]).as_deref(),
            Some("rotor")
        );
        assert_eq!(
            nearest(
                "FirstOrder",
                ["Blocks.Continuous.FirstOrder", "Blocks.Math.Gain"]
            )
            .as_deref(),
            Some("Blocks.Continuous.FirstOrder")
        );
        assert_eq!(
            nearest(
                "Blocks.Continuous.FirstOrdr",
                ["Blocks.Continuous.FirstOrder"]
            )
            .as_deref(),
            Some("Blocks.Continuous.FirstOrder")
        );
        assert_eq!(nearest("zzzzzz", ["rotor", "sensor"]), None);
        assert_eq!(nearest("k", ["T2", "k2"]).as_deref(), Some("k2"));
    }
}
