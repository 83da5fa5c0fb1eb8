//! The study window of `rpar study run`: who and which condition, the
//! elapsed time, the last refusal, "Finish trial", and after the trial the
//! questionnaire (Appendix C, Part II; Part I comes from the log).

use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use rpar_study::{COMMENTS_QUESTION, Questionnaire, RATED_QUESTIONS, YES_NO_QUESTIONS};

use crate::study::{StudyCommand, StudyCommands, StudyRun, TrialPhase};

/// The study window (add after [`crate::study::start_trial`]).
pub struct StudyPanelPlugin;

impl Plugin for StudyPanelPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<QuestionnaireForm>().add_systems(EguiPrimaryContextPass, study_window.in_set(crate::panels::PanelsSet));
    }
}

/// The questionnaire as being filled in: nothing is preset, so an
/// unanswered question is visibly unanswered.
#[derive(Resource, Debug, Clone, Default)]
pub struct QuestionnaireForm {
    /// Yes/no answers.
    pub yes_no: [Option<bool>; 3],
    /// Ratings 1–5.
    pub ratings: [Option<u8>; 7],
    /// Comments.
    pub comments: String,
    /// Part I as read back from the trial log (once the trial ended).
    pub part_one: Option<String>,
}

impl QuestionnaireForm {
    /// The answers, once every question has one.
    pub fn answers(&self) -> Option<Questionnaire> {
        let yes_no = [self.yes_no[0]?, self.yes_no[1]?, self.yes_no[2]?];
        let mut ratings = [0u8; 7];
        for (r, a) in ratings.iter_mut().zip(self.ratings) {
            *r = a?;
        }
        Some(Questionnaire { yes_no, ratings, comments: self.comments.trim().to_owned() })
    }
}

fn study_window(
    mut contexts: EguiContexts,
    dock: Option<ResMut<crate::dock::Dock>>,
    run: Res<StudyRun>,
    mut commands: ResMut<StudyCommands>,
    mut form: ResMut<QuestionnaireForm>,
    mut exit: MessageWriter<AppExit>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let p = &run.profile.profile;
    let title = format!("Study — {} condition {}", p.study_task.slug(), p.condition);
    let header = |ui: &mut egui::Ui| {
        ui.label(format!("participant {} · {}", run.participant, p.name));
        if let Some(e) = run.log_error() {
            ui.colored_label(egui::Color32::RED, format!("THE TRIAL LOG CANNOT BE WRITTEN: {e}"));
        }
    };
    match run.phase() {
        TrialPhase::Running => {
            let contents = |ui: &mut egui::Ui| {
                ui.strong(&title);
                header(ui);
                ui.label(format!("time {:.0} s", run.elapsed_s()));
                if let Some(n) = p.control_points {
                    ui.label(format!("use exactly {n} control points"));
                }
                if let Some(why) = run.last_refusal() {
                    ui.colored_label(egui::Color32::LIGHT_RED, format!("not allowed: {why}"));
                }
                if ui.button("Finish trial").clicked() {
                    commands.0.push(StudyCommand::Finish);
                }
            };
            // Docked at the top of the column, clear of the 3-D view; a
            // trial without panels still gets its window.
            match dock {
                Some(mut dock) => dock.section(ctx, "Study trial", contents),
                None => {
                    egui::Window::new("Study trial").anchor(egui::Align2::RIGHT_TOP, [-12.0, 12.0]).resizable(false).show(ctx, contents);
                }
            }
        }
        // The trial is over: the questionnaire covers the editor.
        phase => {
            egui::Modal::new(egui::Id::new("rpar-study-questionnaire")).show(ctx, |ui| {
                ui.set_width(680.0);
                ui.heading(title);
                header(ui);
                ui.separator();
                let part_one = form.part_one.get_or_insert_with(|| part_one(&run)).clone();
                ui.label(part_one);
                ui.separator();
                if phase == TrialPhase::Questionnaire {
                    let height = ctx.content_rect().height() * 0.8;
                    egui::ScrollArea::vertical().max_height(height).min_scrolled_height(height.min(560.0)).show(ui, |ui| questionnaire(ui, &mut form, &mut commands));
                } else {
                    ui.label("Thank you. The trial and your answers are saved.");
                    ui.weak(run.log_path.display().to_string());
                    if ui.button("Close").clicked() {
                        exit.write(AppExit::Success);
                    }
                }
            });
        }
    }
    Ok(())
}

fn questionnaire(ui: &mut egui::Ui, form: &mut QuestionnaireForm, commands: &mut StudyCommands) {
    ui.strong("Questionnaire");
    for (i, q) in YES_NO_QUESTIONS.iter().enumerate() {
        ui.label(format!("{}. {q}", i + 1));
        ui.horizontal(|ui| {
            ui.add_space(16.0);
            ui.radio_value(&mut form.yes_no[i], Some(true), "yes");
            ui.radio_value(&mut form.yes_no[i], Some(false), "no");
        });
    }
    ui.separator();
    ui.weak("1 = easy … 5 = difficult");
    for (i, q) in RATED_QUESTIONS.iter().enumerate() {
        ui.label(format!("{}. {q}", i + 4));
        ui.horizontal(|ui| {
            ui.add_space(16.0);
            for v in 1..=5u8 {
                ui.radio_value(&mut form.ratings[i], Some(v), v.to_string());
            }
        });
    }
    ui.separator();
    ui.label(format!("11. {COMMENTS_QUESTION}"));
    ui.add(egui::TextEdit::multiline(&mut form.comments).desired_rows(3).desired_width(f32::INFINITY));
    let answers = form.answers();
    let missing = answers.is_none();
    ui.add_enabled_ui(!missing, |ui| {
        if ui.button("Submit").clicked()
            && let Some(q) = answers
        {
            commands.0.push(StudyCommand::Submit(q));
        }
    });
    if missing {
        ui.weak("answer every question to submit");
    }
}

/// Part I of the questionnaire (Table C-1) from the trial log: training
/// time, time to complete, control points, seconds per workflow step.
fn part_one(run: &StudyRun) -> String {
    let read = match rpar_study::read_log(&run.log_path) {
        Ok(r) => r,
        Err(e) => return format!("Part I unavailable: {e}"),
    };
    let trial = match rpar_study::Trial::from_records(&read.records, &run.log_path) {
        Ok(t) => t,
        Err(e) => return format!("Part I unavailable: {e}"),
    };
    let time = trial.time_to_completion_s.map_or_else(|| "not completed".to_owned(), |t| format!("{t:.0} s"));
    let steps: Vec<String> = trial.step_s.iter().map(|(s, t)| format!("{s} {t:.0} s")).collect();
    let mut text = format!("Part I (from the log): training {:.0} min · time to complete {time} · control points {}", run.profile.profile.training_s / 60.0, trial.control_points);
    if !steps.is_empty() {
        text += &format!(" · {}", steps.join(", "));
    }
    text
}
