use super::*;
use crate::run::{Counts, RunFacts};
use crate::summary::Fields;

struct Named(&'static str);

impl Case for Named {
    fn name(&self) -> &'static str {
        self.0
    }
}

fn summary(controller: &str, final_error_m: f64) -> Summary {
    Summary {
        robot: "r".into(),
        scenario: "s".into(),
        controller: controller.into(),
        noise: "ideal".into(),
        mode: "lockstep".into(),
        start: vec![0.0],
        target: vec![1.0],
        final_position: vec![1.0],
        final_position_estimated: None,
        final_error_m,
        final_orientation_error_rad: None,
        feature_error_final: 0.0,
        final_q: Default::default(),
        fields: Fields::default(),
        lambda_per_s: 1.0,
        period_s: 0.001,
        duration_s: 1.0,
        ticks: 1,
        converged: true,
        tolerance_m: 1e-3,
        tolerance_rad: None,
        saturated_ticks: 0,
        invalid_ticks: 0,
        stop_reason: None,
    }
}

fn output(label: &str) -> RunOutput<Summary> {
    let (law, error) = label.split_once(' ').unwrap();
    let facts = RunFacts {
        mode: "lockstep".into(),
        law: law.into(),
        counts: Counts::default(),
        feature_error_final: 0.0,
        stop_reason: None,
    };
    RunOutput { summary: summary(law, error.parse().unwrap()), trajectory: vec![], facts, readout: None }
}

const CASES: [Named; 2] = [Named("A"), Named("B")];

/// Runs `CASES` × two gains, each run's error its case's index plus the gain.
fn runs() -> Runs<'static, Named, f64> {
    let out = std::env::temp_dir().join(format!("legservo-experiments-{}", std::process::id()));
    let mut run_all = |labelled: Vec<(String, f64)>| -> Result<Vec<RunOutput<Summary>>, OutputError> {
        Ok(labelled.iter().map(|(label, _)| output(label)).collect())
    };
    let mut ci = 0.0;
    let runs = run_cases(&out, &CASES, &[1.0, 10.0], &mut run_all, |case, gain| {
        let error = ci + gain;
        if gain == 10.0 {
            ci += 1.0;
        }
        Ok((format!("{}{gain} {error}", case.name()), gain))
    })
    .unwrap();
    assert!(out.is_dir(), "run_cases creates the output folder");
    let _ = std::fs::remove_dir(&out);
    runs
}

#[test]
fn cases_run_variant_by_variant_and_come_back_to_their_case() {
    let runs = runs();
    let got: Vec<_> = runs.runs.iter().map(|r| (r.case, r.variant, r.output.summary.controller.as_str())).collect();
    assert_eq!(got, [(0, 1.0, "A1"), (0, 10.0, "A10"), (1, 1.0, "B1"), (1, 10.0, "B10")]);
    assert_eq!(runs.find(1, 1.0).map(|o| o.summary.final_error_m), Some(2.0));
    assert_eq!(runs.find(0, 10.0).map(|o| o.summary.final_error_m), Some(10.0));
    assert!(runs.find(2, 1.0).is_none() && runs.find(0, 5.0).is_none());
    assert_eq!(runs.of_case(1).map(|r| r.variant).collect::<Vec<_>>(), [1.0, 10.0]);
}

#[test]
fn a_failing_scenario_stops_the_experiment_before_any_run() {
    let out = std::env::temp_dir().join(format!("legservo-experiments-fail-{}", std::process::id()));
    let mut ran = false;
    let mut run_all = |_: Vec<(String, ())>| -> Result<Vec<RunOutput<Summary>>, OutputError> {
        ran = true;
        Ok(vec![])
    };
    let r = run_cases(&out, &CASES, &[()], &mut run_all, |case, ()| match case.name() {
        "B" => Err(OutputError::Json { path: "B".into(), message: "invalid".into() }),
        _ => Ok(("A".into(), ())),
    });
    let _ = std::fs::remove_dir(&out);
    assert!(matches!(r, Err(OutputError::Json { .. })));
    assert!(!ran);
}

#[test]
fn results_list_each_run_under_its_case_with_its_variants_fields() {
    #[derive(Serialize)]
    struct Gain {
        lambda: f64,
    }
    let runs = runs();
    let plain = serde_json::to_string(&runs.results("e", |_| ())).unwrap();
    assert!(
        plain.starts_with(r#"{"experiment":"e","runs":[{"case":"A","robot":"r","scenario":"s","controller":"A1""#),
        "{plain}"
    );
    assert!(plain.contains(r#"{"case":"B","robot":"r","scenario":"s","controller":"B10""#), "{plain}");
    let text = serde_json::to_string(&runs.results("e", |lambda| Gain { lambda })).unwrap();
    assert!(text.contains(r#"{"case":"A","lambda":1.0,"robot":"r""#), "{text}");
    assert!(text.contains(r#"{"case":"B","lambda":10.0,"robot":"r""#), "{text}");
}

#[test]
fn the_table_head_is_title_paragraph_and_header_row() {
    let head = table_head("e", NoiseModel::Ideal, "About.", "case | e (m) | f");
    assert_eq!(head, "# e, noise `ideal`, lockstep\n\nAbout.\n\n| case | e (m) | f |\n|---|---|---|\n");
}

#[test]
fn a_grid_visits_what_the_model_reaches_with_its_neighbours_on_the_grid() {
    // reaches a + b < 1.5 on [0, 1]²: (0, 0), (0, 1), (1, 0) of a 2 × 2 grid
    let grid = Grid::scan((0.0, 1.0), (0.0, 1.0), 2, |a, b| (a + b < 1.5).then_some(10.0 * a + b));
    let mut seen = vec![];
    grid.for_each(|ij, p, v, nb| seen.push((ij, p, *v, nb.iter().map(|n| n.copied()).collect::<Vec<_>>())));
    assert_eq!(
        seen,
        [
            (0, (0.0, 0.0), 0.0, vec![Some(10.0), Some(1.0)]),
            (1, (0.0, 1.0), 1.0, vec![None]),
            (1, (1.0, 0.0), 10.0, vec![None]),
        ]
    );
    assert!(sign_changes(-1.0, 1.0) && !sign_changes(2.0, 3.0) && !sign_changes(-2.0, -3.0));
}

#[test]
fn a_dots_figure_draws_its_sets_in_order_then_the_marks() {
    let fig = dots_figure("t", ("x", "y"), 300, &[("a", &[(0.0, 0.0)], [1, 2, 3]), ("b", &[(1.0, 1.0)], [4, 5, 6])]);
    let fig = with_marks(fig, "marks", &[("m1".into(), (0.5, 0.5)), ("m2".into(), (0.2, 0.8))]);
    let names: Vec<&str> = fig.series.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["a", "b", "marks"]);
    assert_eq!(fig.series[2].points, [(0.5, 0.5), (0.2, 0.8)]);
    assert_eq!(fig.annotations.len(), 2);
    assert_eq!((fig.width_px, fig.height_px), (300, 300));
}

#[test]
fn case_figures_go_to_one_file_per_case_and_their_firsts_to_the_grid() {
    let out = std::env::temp_dir().join(format!("legservo-experiments-figs-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let runs = runs();
    let mut seen = vec![];
    runs.write_case_figures(
        &out,
        "all.png",
        |g| format!("g{g}"),
        |case, runs| {
            seen.push((case.name(), runs.iter().map(|(n, _)| n.to_string()).collect::<Vec<_>>()));
            let fig =
                Figure::new(case.name(), "x", "y").with_series(Series::line("l", vec![(0.0, 1.0), (1.0, 2.0)], [0; 3]));
            Ok(vec![fig; if case.name() == "A" { 1 } else { 2 }])
        },
    )
    .unwrap();
    assert_eq!(seen, [("A", vec!["g1".to_string(), "g10".into()]), ("B", vec!["g1".into(), "g10".into()])]);
    for f in ["a.png", "b.png", "all.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
