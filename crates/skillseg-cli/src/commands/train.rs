use crate::{data, progress};
use skillseg_recognize::{Lineage, ModelFile, SearchMode, WeightedTrainingSet};
use skillseg_svm::GridSearch;
use std::path::PathBuf;
use std::time::Instant;

/// The search modes selectable on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SearchChoice {
    /// The paper's greedy search on SVM decision scores.
    Paper,
    /// Exact search on calibrated probabilities (default).
    Exact,
}

impl SearchChoice {
    /// The recogniser's mode for this choice.
    pub fn mode(self) -> SearchMode {
        match self {
            SearchChoice::Paper => SearchMode::Paper,
            SearchChoice::Exact => SearchMode::DEFAULT_EXACT,
        }
    }
}

/// Arguments of `skillseg train`.
#[derive(clap::Args)]
pub struct Args {
    /// Labelled demonstration files or directories of them.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Only the files of these users (needs the directory's manifest.json), e.g. 1,2,3.
    #[arg(long, value_delimiter = ',')]
    pub users: Option<Vec<u32>>,
    /// Where to write the model file.
    #[arg(long, short)]
    pub out: PathBuf,
    /// How the combined recognition searches the segments pool.
    #[arg(long, value_enum, default_value_t = SearchChoice::Exact)]
    pub search: SearchChoice,
    /// The features both SVMs see: `paper` (the paper's 35), `transfer` (default with the exact
    /// search; carries over between robots), or feature groups joined by `+`
    /// (kinematics, wrench, sums, table1, extent, log_scale, direction, path_shape, force_profile). `--search paper` defaults to the paper's features.
    #[arg(long)]
    pub features: Option<skillseg_recognize::FeatureSet>,
    /// Choose C and γ of the window SVM by 5-fold cross-validation on a grid first.
    #[arg(long)]
    pub grid_search: bool,
    /// JSON file of settings to change, nested as the `params` object of a model file, e.g.
    /// `{"symbolic": {"force_threshold_n": 8.0, "payload_direction_base": [0, 0, -1]}}`; applied
    /// after --search.
    #[arg(long, value_name = "JSON")]
    pub params: Option<PathBuf>,
}

/// Runs `skillseg train`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let mut params =
        skillseg_frontend::params_for_search(args.search.mode(), args.features.clone());
    // Settings are checked before the data are read.
    if let Some(path) = &args.params {
        params = data::params_with_overrides(&params, path)?;
    }
    let files = data::demonstration_files(&args.data, args.users.as_deref())?;
    let demos = data::read_demonstrations(&files)?;
    if args.grid_search {
        let set = params.training_set(&demos, &|_, _, _| {})?;
        let grid = GridSearch {
            c_values: vec![1.0, 10.0, 100.0, 1000.0],
            gamma_values: vec![0.001, 0.01, 0.1, 1.0],
            ..GridSearch::new(params.window_svm.clone())
        };
        let rows = skillseg_svm::Features::from_rows(&set.windows)?;
        let labels: Vec<usize> = set
            .window_labels
            .iter()
            .filter_map(|&skill| skillseg_recognize::classifier::class_index(skill))
            .collect();
        let bar = progress::bar("grid search", 0);
        let result = grid.run(&rows, &labels, &|done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        })?;
        bar.finish_and_clear();
        for cell in &result.cells {
            println!(
                "  C = {:<8} γ = {:<8} cross-validated window accuracy {:.4}",
                cell.c, cell.gamma, cell.accuracy
            );
        }
        println!(
            "grid search: best C = {}, γ = {} ({:.4})",
            result.best.c, result.best.gamma, result.best.accuracy
        );
        params.window_svm.c = result.best.c;
        params.window_svm.gamma = result.best.gamma;
    }
    let (model, set) = progress::with_bars(|bars| skillseg_frontend::train(&params, &demos, bars))?;
    let trained_on = format!(
        "{} files from {}",
        files.len(),
        data::display_paths(&args.data)
    );
    let window_sv = model.window.support_vectors();
    let segment_sv = model.segment.support_vectors();
    let file = ModelFile::with_training(
        model,
        trained_on,
        &WeightedTrainingSet::new(&set),
        Lineage::default(),
    );
    data::save_model_file(&args.out, &file)?;
    println!(
        "trained on {} demonstrations in {:.1} s: window SVM {window_sv} support vectors, \
         segment SVM {segment_sv}; wrote {}",
        demos.len(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
