//! The paper's (21) generalised to a manipulator of any number of links, as model text.

/// The model of a platform carrying an `n`-link chain: frames `A`, `0` (turning `Omega`) and
/// `1..=n` (frame k turning `wk` relative to k-1), the segments `p_OO1` (moving in 0),
/// `p_O{k}O{k+1}` (fixed in k) and `p_O{n}j` (fixed in n), the modes `fixed` and `limited`, and
/// `eq21`, the acceleration of j relative to O seen from the inertial frame.
pub fn chain_model(n: usize) -> String {
    let mut s = String::from("frame A;\nframe 0 in A turns Omega;\n");
    for k in 1..=n {
        s.push_str(&format!("frame {k} in {} turns w{k};\n", k - 1));
    }
    s.push_str("vector p_OO1 moves in 0;\n");
    let mut segments = vec!["p_OO1".to_string()];
    for k in 1..n {
        let name = format!("p_O{k}O{}", k + 1);
        s.push_str(&format!("vector {name} fixed in {k};\n"));
        segments.push(name);
    }
    if n > 0 {
        s.push_str(&format!("vector p_O{n}j fixed in {n};\n"));
        segments.push(format!("p_O{n}j"));
    }
    let omegas: Vec<String> = std::iter::once("Omega".to_string())
        .chain((1..=n).map(|k| format!("w{k}")))
        .collect();
    if n > 0 {
        let ws: Vec<String> = (1..=n).map(|k| format!("w{k}")).collect();
        s.push_str(&format!(
            "mode fixed {{ zero {}; fixed p_OO1; }}\n",
            ws.join(", ")
        ));
    }
    s.push_str(&format!(
        "mode limited {{ small {} degree 2; }}\n",
        omegas.join(", ")
    ));
    s.push_str(&format!(
        "/// d²p_Oj/dt² for a {n}-link manipulator.\nderive eq21 = dd[A]({});\n",
        segments.join(" + ")
    ));
    s
}
