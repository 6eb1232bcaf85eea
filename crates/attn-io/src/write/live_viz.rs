//! The channels of `viz.mcap`, published as frames are answered (`attn live --serve`): the
//! same topics, schemas and messages, logged to a [`foxglove::Context`] that a Foxglove
//! WebSocket server (or any other foxglove sink) is attached to.
//!
//! | topic | when |
//! |---|---|
//! | `/attn/attention_map` | when [`LiveViz::map`] is called (the caller paces it) |
//! | `/attn/targets` | with each map, so that a viewer who connects late sees them |
//! | `/attn/head`, `/attn/transforms`, `/attn/fov` | each pose, as it arrives |
//! | `/attn/posterior` | each frame, when it is answered |
//!
//! A channel with no subscriber costs nothing: the messages are built only for channels that a
//! sink listens to. The map, the one large message (20 bytes a point), is built and sent on a
//! thread of its own, so that it never delays a frame: a map asked for while the last one is
//! still being sent is skipped.

use std::sync::Arc;
use std::sync::mpsc;

use attn_core::{AttentionMap, FovParams, GaussianMixture, HeadPose, NamedTarget, PointCloud};
use foxglove::messages::{FrameTransform, PointCloud as FoxglovePointCloud, PoseInFrame, SceneUpdate};
use foxglove::{Channel, ChannelBuilder, Context, RawChannel, Schema};

use crate::error::{Error, Result};
use crate::write::track::TrackRow;
use crate::write::viz::{
    HeadMessages, components_update, fov_lines, head_messages, map_cloud, named_targets_update, posterior_message,
    posterior_schema,
};

/// What `/attn/targets` shows.
enum Shown {
    Model(GaussianMixture),
    Targets(Vec<NamedTarget>),
}

/// `viz.mcap`'s channels on a context of their own, for a live run (named targets or a model).
pub struct LiveViz {
    context: Arc<Context>,
    map: Arc<Channel<FoxglovePointCloud>>,
    targets: Arc<Channel<SceneUpdate>>,
    head: Channel<PoseInFrame>,
    transforms: Channel<FrameTransform>,
    fov: Channel<SceneUpdate>,
    posterior: Arc<RawChannel>,
    names: Vec<String>,
    lines: Vec<[f64; 3]>,
    /// The map's values, while the sender does not hold them.
    values: Option<Vec<f32>>,
    /// To the map's sender: values to send, at a time.
    to_sender: Option<mpsc::SyncSender<(Vec<f32>, u64)>>,
    /// From the map's sender: the values, once sent.
    from_sender: mpsc::Receiver<Vec<f32>>,
    sender: Option<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for LiveViz {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveViz").field("names", &self.names).finish_non_exhaustive()
    }
}

impl LiveViz {
    /// The channels for a run over `targets`, or the components of `model` when given (output
    /// `names`, `none` last), in `cloud`, the field of view drawn as `fov`. `/attn/targets`
    /// shows the model's components as viz.mcap does, or else the targets' boxes and spheres.
    ///
    /// # Errors
    /// [`Error::Write`] if the posterior's JSON channel cannot be made.
    pub fn new(
        names: &[String],
        targets: &[NamedTarget],
        model: Option<&GaussianMixture>,
        fov: &FovParams,
        cloud: &PointCloud,
    ) -> Result<Self> {
        let context = Context::new();
        let posterior = ChannelBuilder::new("/attn/posterior")
            .context(&context)
            .message_encoding("json")
            .schema(Schema::new("attn.Posterior", "jsonschema", posterior_schema(names)))
            .build_raw()
            .map_err(|e| Error::write(std::path::Path::new("/attn/posterior"), std::io::Error::other(e.to_string())))?;
        // the cloud's points in its own (leaf) order, the order of
        // AttentionMap::values_leaf_order_into
        let (x, y, z) = cloud.coords();
        let points: Vec<[f32; 3]> = x.iter().zip(y).zip(z).map(|((&x, &y), &z)| [x, y, z]).collect();
        let map = Arc::new(ChannelBuilder::new("/attn/attention_map").context(&context).build());
        let targets_channel = Arc::new(ChannelBuilder::new("/attn/targets").context(&context).build());
        let (to_sender, inbox) = mpsc::sync_channel::<(Vec<f32>, u64)>(1);
        let (outbox, from_sender) = mpsc::channel();
        let sender = {
            let (map, targets_channel) = (map.clone(), targets_channel.clone());
            let shown = match model {
                Some(m) => Shown::Model(m.clone()),
                None => Shown::Targets(targets.to_vec()),
            };
            let values = vec![0.0; points.len()];
            std::thread::Builder::new()
                .name("attn-live-map".into())
                .spawn(move || {
                    for (values, t) in inbox {
                        let max = values.iter().copied().fold(0.0f32, f32::max);
                        map.log_with_time(&map_cloud(&points, &values, max, t), t);
                        let update = match &shown {
                            Shown::Model(m) => components_update(m, t),
                            Shown::Targets(named) => named_targets_update(named, t),
                        };
                        targets_channel.log_with_time(&update, t);
                        if outbox.send(values).is_err() {
                            break;
                        }
                    }
                })
                .map(|thread| (thread, values))
                .map_err(|e| Error::write(std::path::Path::new("/attn/attention_map"), e))?
        };
        Ok(LiveViz {
            map,
            targets: targets_channel,
            head: ChannelBuilder::new("/attn/head").context(&context).build(),
            transforms: ChannelBuilder::new("/attn/transforms").context(&context).build(),
            fov: ChannelBuilder::new("/attn/fov").context(&context).build(),
            posterior,
            context,
            names: names.to_vec(),
            lines: fov_lines(fov, 2.0),
            values: Some(sender.1),
            to_sender: Some(to_sender),
            from_sender,
            sender: Some(sender.0),
        })
    }

    /// The context the channels log to: attach a sink (a WebSocket server) to it.
    pub fn context(&self) -> &Arc<Context> {
        &self.context
    }

    /// A pose as it arrives: the head, its transform and the field of view.
    pub fn pose(&self, p: &HeadPose) {
        if !(self.head.has_sinks() || self.transforms.has_sinks() || self.fov.has_sinks()) {
            return;
        }
        let t = p.timestamp_ns;
        match head_messages(p, &self.lines) {
            HeadMessages::Pose { head, transform, fov } => {
                self.head.log_with_time(&head, t);
                self.transforms.log_with_time(&transform, t);
                self.fov.log_with_time(&fov, t);
            }
            HeadMessages::NoPose { fov } => self.fov.log_with_time(&fov, t),
        }
    }

    /// An answered frame: its posterior over `names` (the frame's output names: those given to
    /// [`LiveViz::new`], or more when a learned model's refit has named a new component; the
    /// schema lists the first).
    pub fn frame(&self, row: &TrackRow, names: &[String]) {
        if self.posterior.has_sinks() {
            let message = posterior_message(names, row);
            self.posterior.log_with_meta(&message, foxglove::PartialMetadata::with_log_time(row.timestamp_ns));
        }
    }

    /// Sends the map at time `t` (coloured on its own maximum) and the targets again, unless
    /// nothing listens, or the last map is still being sent (then this one is skipped; with
    /// `wait`, it waits for the last one instead). Returns whether the map went to be sent.
    ///
    /// # Errors
    /// The map's, if its cloud is not the one given to [`LiveViz::new`].
    pub fn map(&mut self, map: &AttentionMap, t: u64, wait: bool) -> Result<bool> {
        if !(self.map.has_sinks() || self.targets.has_sinks()) {
            return Ok(false);
        }
        let values = match self.values.take() {
            Some(values) => Some(values),
            None if wait => self.from_sender.recv().ok(),
            None => self.from_sender.try_recv().ok(),
        };
        let (Some(mut values), Some(to_sender)) = (values, &self.to_sender) else { return Ok(false) };
        if let Err(source) = map.values_leaf_order_into(&mut values) {
            self.values = Some(values);
            return Err(Error::Core { path: "the live attention map".into(), source });
        }
        Ok(to_sender.send((values, t)).is_ok())
    }

    /// Waits for the map being sent, then stops the map's thread (as dropping it does).
    pub fn finish(self) {}
}

impl Drop for LiveViz {
    fn drop(&mut self) {
        // the map's thread ends when its inbox closes
        self.to_sender.take();
        if let Some(thread) = self.sender.take() {
            let _ = thread.join();
        }
    }
}
