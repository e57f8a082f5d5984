//! What every robot's experiments share: cases × variants (laws, gains)
//! laid out as labelled scenarios and run through the experiment's
//! [`RunAll`], the runs paired back to their cases, `results.json`, the
//! figures per case, the table's head and `table.md`; and the singularity
//! maps' pieces: a grid scan of a slice and its figure of point sets.

use std::fmt::Write as _;
use std::path::Path;

use kinematics::NoiseModel;
use plot::{Annotation, Figure, Series, PALETTE};
use serde::Serialize;

use crate::output::{create_dir, write_json, OutputError};
use crate::run::{RunAll, RunOutput, Sample};
use crate::summary::Summary;

/// A case of an experiment, known by its name (`results.json`, the figure
/// files, the tables).
pub trait Case {
    fn name(&self) -> &'static str;
}

/// A case that is one target: its name, the pose `T` to reach and a word
/// on where it lies (the Delta's and the Gough–Stewart's experiments).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target<T> {
    pub name: &'static str,
    pub target: T,
    pub about: &'static str,
}

impl<T> Case for Target<T> {
    fn name(&self) -> &'static str {
        self.name
    }
}

/// One of the two laws of a leg-observing robot's experiment: the law, its
/// word in a run's label and its name on a figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Law<L> {
    pub law: L,
    pub word: &'static str,
    pub label: &'static str,
}

/// The leg-direction law and the line-based law, in this order.
pub const fn leg_direction_and_line<L>(direction: L, line: L) -> [Law<L>; 2] {
    [
        Law { law: direction, word: "direction", label: "leg-direction" },
        Law { law: line, word: "line", label: "line-based" },
    ]
}

/// One run of an experiment: its case (an index into the cases), its
/// variant and what it produced.
#[derive(Debug, Clone)]
pub struct CaseOutput<V> {
    pub case: usize,
    pub variant: V,
    pub output: RunOutput<Summary>,
}

/// An experiment's runs, case by case and, within a case, variant by
/// variant.
pub struct Runs<'c, C, V> {
    pub cases: &'c [C],
    pub runs: Vec<CaseOutput<V>>,
}

/// Creates `out`, then runs every case with every variant through
/// `run_all`, in one batch: `scenario(case, variant)` gives each run's label
/// and scenario.
pub fn run_cases<'c, C, V: Copy, Sc, E: From<OutputError>>(
    out: &Path,
    cases: &'c [C],
    variants: &[V],
    run_all: &mut RunAll<'_, Sc, Summary, E>,
    mut scenario: impl FnMut(&C, V) -> Result<(String, Sc), E>,
) -> Result<Runs<'c, C, V>, E> {
    create_dir(out)?;
    let mut keys = Vec::with_capacity(cases.len() * variants.len());
    let mut labelled = Vec::with_capacity(keys.capacity());
    for (ci, case) in cases.iter().enumerate() {
        for &variant in variants {
            labelled.push(scenario(case, variant)?);
            keys.push((ci, variant));
        }
    }
    let runs = keys
        .into_iter()
        .zip(run_all(labelled)?)
        .map(|((case, variant), output)| CaseOutput { case, variant, output })
        .collect();
    Ok(Runs { cases, runs })
}

/// A run in `results.json`: its case's name, what `with` adds (a
/// variant's fields, or nothing) and its summary.
#[derive(Debug, Serialize)]
pub struct CaseRun<'a, X> {
    pub case: &'a str,
    #[serde(flatten)]
    pub with: X,
    #[serde(flatten)]
    pub summary: &'a Summary,
}

/// `results.json`: the experiment's name and its runs.
#[derive(Debug, Serialize)]
pub struct Results<'a, X> {
    pub experiment: &'a str,
    pub runs: Vec<CaseRun<'a, X>>,
}

impl<C: Case, V: Copy + PartialEq> Runs<'_, C, V> {
    /// The runs of case `ci`, in variant order.
    pub fn of_case(&self, ci: usize) -> impl Iterator<Item = &CaseOutput<V>> {
        self.runs.iter().filter(move |r| r.case == ci)
    }

    /// The run of case `ci` with `variant`.
    pub fn find(&self, ci: usize, variant: V) -> Option<&RunOutput<Summary>> {
        self.runs.iter().find(|r| r.case == ci && r.variant == variant).map(|r| &r.output)
    }

    /// The runs as `results.json` lists them, each with `with(variant)`.
    pub fn results<'a, X>(&'a self, experiment: &'a str, with: impl Fn(V) -> X) -> Results<'a, X> {
        let runs = self
            .runs
            .iter()
            .map(|r| CaseRun { case: self.cases[r.case].name(), with: with(r.variant), summary: &r.output.summary })
            .collect();
        Results { experiment, runs }
    }

    /// Writes `results.json` into `out`.
    pub fn write_results<X: Serialize>(
        &self,
        out: &Path,
        experiment: &str,
        with: impl Fn(V) -> X,
    ) -> Result<(), OutputError> {
        write_json(&out.join("results.json"), &self.results(experiment, with))
    }

    /// Per case, the figures `figures(case, runs)` draws from its runs (each
    /// named `label(variant)`), written to `<case name in lower case>.png`
    /// (one figure as it is, several as a grid of one column); the first
    /// figure of every case written, two to a row, to `grid`.
    pub fn write_case_figures(
        &self,
        out: &Path,
        grid: &str,
        label: impl Fn(V) -> String,
        mut figures: impl FnMut(&C, &[(&str, &[Sample])]) -> Result<Vec<Figure>, OutputError>,
    ) -> Result<(), OutputError> {
        let mut firsts = Vec::with_capacity(self.cases.len());
        for (ci, case) in self.cases.iter().enumerate() {
            let names: Vec<String> = self.of_case(ci).map(|r| label(r.variant)).collect();
            let runs: Vec<(&str, &[Sample])> =
                self.of_case(ci).zip(&names).map(|(r, name)| (name.as_str(), r.output.trajectory.as_slice())).collect();
            let mut figs = figures(case, &runs)?;
            let path = out.join(format!("{}.png", case.name().to_lowercase()));
            match figs.as_slice() {
                [one] => save_figure(one, &path)?,
                _ => save_grid(&figs, 1, &path)?,
            }
            if !figs.is_empty() {
                firsts.push(figs.swap_remove(0));
            }
        }
        save_grid(&firsts, 2, &out.join(grid))
    }
}

/// Writes `figure` to `path` (PNG).
pub fn save_figure(figure: &Figure, path: &Path) -> Result<(), OutputError> {
    figure.save_png(path).map_err(OutputError::plot(path))
}

/// Writes `figures`, `columns` to a row, to `path` (PNG).
pub fn save_grid(figures: &[Figure], columns: usize, path: &Path) -> Result<(), OutputError> {
    plot::save_grid_png(figures, columns, path).map_err(OutputError::plot(path))
}

/// The head of an experiment's table: its title (name, noise, lockstep),
/// `about` as a paragraph, and the header row of `columns` (their names
/// between ` | `).
pub fn table_head(experiment: &str, noise: NoiseModel, about: &str, columns: &str) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "# {experiment}, noise `{}`, lockstep\n", noise.name());
    let _ = writeln!(t, "{about}\n");
    let _ = writeln!(t, "| {columns} |");
    let _ = writeln!(t, "|{}", "---|".repeat(columns.split(" | ").count()));
    t
}

/// Writes `table` to `out/table.md` and gives it back.
pub fn write_table(out: &Path, table: String) -> Result<String, OutputError> {
    let path = out.join("table.md");
    std::fs::write(&path, &table).map_err(OutputError::io(&path))?;
    Ok(table)
}

/// An `n × n` grid of a slice, `a ∈ a_range` by `b ∈ b_range`, with a
/// model's value at each point (`None` where it does not reach).
pub struct Grid<M> {
    a_range: (f64, f64),
    b_range: (f64, f64),
    cells: Vec<Vec<Option<M>>>,
}

impl<M> Grid<M> {
    /// `at(a, b)` at every point of the grid.
    pub fn scan(a_range: (f64, f64), b_range: (f64, f64), n: usize, at: impl Fn(f64, f64) -> Option<M>) -> Self {
        let c = |r: (f64, f64), k: usize| coord(r, k, n);
        let cells = (0..n).map(|i| (0..n).map(|j| at(c(a_range, i), c(b_range, j))).collect()).collect();
        Self { a_range, b_range, cells }
    }

    /// Calls `f(i + j, (a, b), value, neighbours)` at every point the model
    /// reaches, `i` and `j` ascending; `neighbours` holds the values at
    /// `i + 1` and at `j + 1` where those lie on the grid (`None` where the
    /// model does not reach them).
    pub fn for_each(&self, mut f: impl FnMut(usize, (f64, f64), &M, &[Option<&M>])) {
        let n = self.cells.len();
        for i in 0..n {
            for j in 0..n {
                let Some(value) = &self.cells[i][j] else { continue };
                let mut neighbours = [None, None];
                let mut k = 0;
                if i + 1 < n {
                    neighbours[k] = self.cells[i + 1][j].as_ref();
                    k += 1;
                }
                if j + 1 < n {
                    neighbours[k] = self.cells[i][j + 1].as_ref();
                    k += 1;
                }
                f(i + j, (coord(self.a_range, i, n), coord(self.b_range, j, n)), value, &neighbours[..k]);
            }
        }
    }
}

/// Point `k` of `n` spread evenly over `range`, its ends included.
fn coord(range: (f64, f64), k: usize, n: usize) -> f64 {
    range.0 + (range.1 - range.0) * k as f64 / (n - 1) as f64
}

/// Whether `a` and `b` differ in sign (a singularity measure's sign change
/// between two grid points).
pub fn sign_changes(a: f64, b: f64) -> bool {
    a.signum() != b.signum()
}

/// A named set of points and its colour.
pub type Dots<'a> = (&'a str, &'a [(f64, f64)], [u8; 3]);

/// A square map of point sets, `size_px` wide, equal aspect: each set
/// drawn as 1-px dots, in order.
pub fn dots_figure(title: &str, axes: (&str, &str), size_px: u32, dots: &[Dots<'_>]) -> Figure {
    let mut fig = Figure::new(title, axes.0, axes.1).with_size(size_px, size_px).with_equal_aspect(true);
    for (name, points, colour) in dots {
        fig = fig.with_series(
            Series::points(name, points.to_vec(), *colour).with_style(plot::Style::Points { radius_px: 1 }),
        );
    }
    fig
}

/// `fig` with `marks` drawn as one set of markers called `name`, each
/// annotated with its own name.
pub fn with_marks(mut fig: Figure, name: &str, marks: &[(String, (f64, f64))]) -> Figure {
    let pts: Vec<(f64, f64)> = marks.iter().map(|(_, p)| *p).collect();
    fig = fig.with_series(Series::markers(name, pts, PALETTE[2]));
    for (text, p) in marks {
        fig = fig.with_annotation(Annotation::new(p.0, p.1, text, [0, 0, 0]));
    }
    fig
}

#[cfg(test)]
#[path = "experiments_tests.rs"]
mod tests;
