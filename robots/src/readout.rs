//! One measurement of a plant state, for every robot and camera: the exact
//! edges, or a rendered frame read by the estimator, whole or in the
//! windows the estimator asked for after the last frame
//! (`[camera.render] readout`).
//!
//! A windowed frame holds, in its windows, exactly the pixels of the whole
//! frame (renderer and noise alike), and the estimator reads nothing else
//! (each read is checked against the windows). Where a frame's searches
//! wanted a pixel its windows did not hold, the estimator is put back as
//! it was before the frame and the same state is rendered whole and read
//! again: so a windowed run gives exactly the lines, and so the
//! trajectory, of a run on whole frames. The first frame, and the frame
//! after one whose searches did not pair up with their windows, are whole.

use camera::{CameraError, CameraStage, RenderError};
use estimator::{EstimatorStage, GreyImage};
use kinematics::{RowSpans, Windows};

/// How rendered frames are read out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Readout {
    /// The windows the estimator asks for.
    #[default]
    Windows,
    /// Every pixel of every frame.
    Full,
}

impl From<scenario::ReadoutName> for Readout {
    fn from(r: scenario::ReadoutName) -> Self {
        match r {
            scenario::ReadoutName::Windows => Self::Windows,
            scenario::ReadoutName::Full => Self::Full,
        }
    }
}

/// What a run's frames were: how many, how many whole and why, and the
/// pixels the windowed ones held.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct ReadoutCounts {
    /// Frames rendered for the estimator (a frame read again counts twice).
    pub frames: u64,
    /// Frames read out in windows.
    pub windowed: u64,
    /// Whole frames the estimator asked for (the first included).
    pub whole_asked: u64,
    /// Windowed frames whose searches wanted a pixel outside the windows,
    /// read again whole.
    pub read_again: u64,
    /// Pixels the windowed frames held, in all.
    pub window_pixels: u64,
}

impl ReadoutCounts {
    /// One line: how many frames, how many in windows, what they held.
    pub fn describe(&self, readout: Readout) -> String {
        if readout == Readout::Full {
            return format!("{} whole (readout = \"full\")", self.frames);
        }
        let mean = if self.windowed > 0 { self.window_pixels as f64 / self.windowed as f64 } else { 0.0 };
        format!(
            "{} rendered: {} in windows ({:.0} pixels a frame), {} whole as asked, {} read again whole",
            self.frames, self.windowed, mean, self.whole_asked, self.read_again
        )
    }
}

/// A rendering run's frame buffer and the windows of its next frame.
#[derive(Debug, Clone)]
pub struct FrameReadout<E> {
    readout: Readout,
    /// The frame (allocated once, at the first frame).
    pub frame: Vec<u8>,
    windows: Windows,
    spans: RowSpans,
    /// The estimator as it was before the last windowed frame.
    before: Option<E>,
    /// A grey level written over the whole frame before each windowed
    /// capture (tests: the estimator must never read it), or none.
    poison: Option<u8>,
    pub counts: ReadoutCounts,
}

impl<E> FrameReadout<E> {
    pub fn new(readout: Readout) -> Self {
        Self {
            readout,
            frame: Vec::new(),
            windows: Windows::full(),
            spans: RowSpans::default(),
            before: None,
            poison: None,
            counts: ReadoutCounts::default(),
        }
    }

    /// Before every windowed capture, fills the frame with `grey`: the
    /// pixels outside the windows then hold it, where a read would show.
    pub fn poison_outside_windows(&mut self, grey: u8) {
        self.poison = Some(grey);
    }

    /// The pixels the last frame held (every pixel for a whole one).
    pub fn spans(&self) -> &RowSpans {
        &self.spans
    }
}

impl<E: EstimatorStage + Clone> FrameReadout<E> {
    /// `state` (stamped `state_stamp_ns`) measured by `camera` and turned
    /// into lines by `estimator`. A failure is the camera's.
    pub fn measure<C>(
        &mut self,
        camera: &mut C,
        state: &C::State,
        state_stamp_ns: u64,
        estimator: &mut E,
    ) -> Result<E::Lines, CameraError>
    where
        C: CameraStage<Edges = E::Edges>,
    {
        let Some((w, h)) = camera.frame_size() else { return Ok(estimator.update(&camera.observe(state)?)) };
        let len = w as usize * h as usize;
        self.frame.resize(len, 0);
        let windowed = self.readout == Readout::Windows && !self.windows.full;
        let lines = if windowed {
            self.spans.build(&self.windows, w, h);
            if let Some(grey) = self.poison {
                self.frame.fill(grey);
            }
            camera.capture_windows(state, &self.spans, &mut self.frame)?;
            self.counts.frames += 1;
            self.counts.windowed += 1;
            self.counts.window_pixels += self.spans.pixels();
            match &mut self.before {
                Some(b) => b.clone_from(estimator),
                None => self.before = Some(estimator.clone()),
            }
            let image = image(&self.frame, w, h)?.windowed(&self.spans).ok_or(size_error(len, len))?;
            let lines = estimator.update_from_image(&image, state_stamp_ns);
            if estimator.missed_reads() == 0 {
                Some(lines)
            } else {
                self.counts.read_again += 1;
                if let Some(b) = &self.before {
                    estimator.clone_from(b);
                }
                None
            }
        } else {
            self.counts.whole_asked += u64::from(self.readout == Readout::Windows);
            None
        };
        let lines = match lines {
            Some(lines) => lines,
            None => {
                camera.capture(state, &mut self.frame)?;
                self.counts.frames += 1;
                self.spans.build(&Windows { full: true, quads: Vec::new() }, w, h);
                estimator.update_from_image(&image(&self.frame, w, h)?, state_stamp_ns)
            }
        };
        if self.readout == Readout::Windows {
            self.windows.clear();
            estimator.next_windows(&mut self.windows);
        }
        Ok(lines)
    }
}

fn size_error(expected: usize, actual: usize) -> CameraError {
    RenderError::BufferSize { expected, actual }.into()
}

fn image(frame: &[u8], w: u32, h: u32) -> Result<GreyImage<'_>, CameraError> {
    GreyImage::new(frame, w, h).ok_or(size_error(w as usize * h as usize, frame.len()))
}
