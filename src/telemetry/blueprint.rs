//! A small blueprint writer: containers, views, view properties and per-view series
//! overrides, logged into a blueprint store and sent with a recording.
//!
//! Written by hand because the Rust SDK's blueprint builder (`rerun::blueprint`, 0.36) has
//! no setters for view properties — the 3-D view's eye (tracking camera), a time-series
//! view's time window, axis range or legend — which the Python SDK has. The entity paths
//! and archetypes are the viewer's own (`container/<id>`, `view/<id>`,
//! `view/<id>/<PropertyArchetype>`, `viewport`, `*_panel`), as the SDK and the Python
//! `rerun.blueprint` module log them.

use rerun::external::re_sdk_types::blueprint::archetypes as bp;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use rerun::{AsComponents, EntityPath, RecordingStream, RecordingStreamBuilder};

/// One element of the layout.
pub enum Node {
    /// A container of nodes.
    Container(Container),
    /// A view.
    View(View),
}

/// Container kinds.
#[derive(Clone, Copy)]
pub enum Kind {
    /// Side by side.
    Horizontal,
    /// One above the other.
    Vertical,
    /// A grid.
    Grid,
    /// Tabs.
    Tabs,
}

/// A container.
pub struct Container {
    id: rerun::external::uuid::Uuid,
    kind: Kind,
    name: Option<String>,
    pub(crate) children: Vec<Node>,
    shares: Option<Vec<f32>>,
    grid_columns: Option<u32>,
}

impl Container {
    /// A container of `kind` holding `children`.
    pub fn new(kind: Kind, children: Vec<Node>) -> Self {
        Self {
            id: rerun::external::uuid::Uuid::new_v4(),
            kind,
            name: None,
            children,
            shares: None,
            grid_columns: None,
        }
    }

    /// Named (the tab's title for a tab of a `Tabs` container).
    pub fn named(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// Column shares (horizontal, grid) or row shares (vertical).
    pub fn shares(mut self, shares: Vec<f32>) -> Self {
        self.shares = Some(shares);
        self
    }

    /// Number of grid columns.
    pub fn columns(mut self, n: u32) -> Self {
        self.grid_columns = Some(n);
        self
    }

    fn path(&self) -> String {
        format!("container/{}", self.id)
    }
}

/// A view: class, name, origin, contents, properties and per-entity overrides.
pub struct View {
    id: rerun::external::uuid::Uuid,
    pub(crate) class: &'static str,
    name: String,
    origin: String,
    contents: Vec<String>,
    properties: Vec<(&'static str, Vec<rerun::SerializedComponentBatch>)>,
    /// Per entity, components overriding those of its visualizer in this view.
    pub(crate) overrides: Vec<(String, Vec<rerun::SerializedComponentBatch>)>,
}

impl View {
    /// A view of `class` ("TimeSeries", "3D", "TextDocument", …) rooted at `origin` (empty:
    /// none set, the viewer's root; its contents then name their entities in full).
    pub fn new(class: &'static str, name: impl Into<String>, origin: impl Into<String>) -> Self {
        Self {
            id: rerun::external::uuid::Uuid::new_v4(),
            class,
            name: name.into(),
            origin: origin.into(),
            contents: vec!["$origin/**".into()],
            properties: Vec::new(),
            overrides: Vec::new(),
        }
    }

    /// The view's entity queries (`+ path/**`, `- path`).
    pub fn contents(mut self, queries: Vec<String>) -> Self {
        self.contents = queries;
        self
    }

    /// A view property (`EyeControls3D`, `TimeAxis`, `PlotLegend`, …).
    pub fn property(mut self, name: &'static str, archetype: &dyn AsComponents) -> Self {
        self.properties
            .push((name, archetype.as_serialized_batches()));
        self
    }

    /// Override how `entity` is drawn in this view: `components` (e.g. a `SeriesLines`
    /// with per-series colours and names) replace the entity's own for the visualizer the
    /// viewer picks for it (its first; for a `Scalars` entity with a `SeriesLines` style,
    /// the series lines).
    pub fn override_entity(
        mut self,
        entity: impl Into<String>,
        components: &dyn AsComponents,
    ) -> Self {
        self.overrides
            .push((entity.into(), components.as_serialized_batches()));
        self
    }

    fn path(&self) -> String {
        format!("view/{}", self.id)
    }

    /// The view's title.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The names of the view's properties (`TimeAxis`, `ScalarAxis`, …).
    pub fn property_names(&self) -> impl Iterator<Item = &str> {
        self.properties.iter().map(|(n, _)| *n)
    }

    /// The view's entity queries.
    pub fn queries(&self) -> &[String] {
        &self.contents
    }

    /// The view's blueprint entity path (for tests and tools).
    pub fn blueprint_path(&self) -> String {
        self.path()
    }
}

impl From<View> for Node {
    fn from(v: View) -> Self {
        Node::View(v)
    }
}

impl From<Container> for Node {
    fn from(c: Container) -> Self {
        Node::Container(c)
    }
}

impl Node {
    fn path(&self) -> String {
        match self {
            Node::Container(c) => c.path(),
            Node::View(v) => v.path(),
        }
    }

    fn log(&self, s: &RecordingStream) -> anyhow::Result<()> {
        match self {
            Node::Container(c) => {
                for ch in &c.children {
                    ch.log(s)?;
                }
                let kind = match c.kind {
                    Kind::Horizontal => bpc::ContainerKind::Horizontal,
                    Kind::Vertical => bpc::ContainerKind::Vertical,
                    Kind::Grid => bpc::ContainerKind::Grid,
                    Kind::Tabs => bpc::ContainerKind::Tabs,
                };
                let mut a = bp::ContainerBlueprint::new(kind).with_contents(
                    c.children
                        .iter()
                        .map(|ch| bpc::IncludedContent(ch.path().as_str().into())),
                );
                if let Some(n) = &c.name {
                    a = a.with_display_name(n.as_str());
                }
                if let Some(sh) = &c.shares {
                    a = match c.kind {
                        Kind::Vertical => {
                            a.with_row_shares(sh.iter().map(|&x| bpc::RowShare(x.into())))
                        }
                        _ => a.with_col_shares(sh.iter().map(|&x| bpc::ColumnShare(x.into()))),
                    };
                }
                if let Some(g) = c.grid_columns {
                    a = a.with_grid_columns(bpc::GridColumns(g.into()));
                }
                s.log(c.path(), &a)?;
            }
            Node::View(v) => {
                s.log(
                    format!("{}/ViewContents", v.path()),
                    &bp::ViewContents::new(
                        v.contents
                            .iter()
                            .map(|q| bpc::QueryExpression(q.as_str().into())),
                    ),
                )?;
                let mut view = bp::ViewBlueprint::new(bpc::ViewClass(v.class.into()))
                    .with_display_name(v.name.as_str());
                if !v.origin.is_empty() {
                    view = view.with_space_origin(v.origin.as_str());
                }
                s.log(v.path(), &view)?;
                for (name, batches) in &v.properties {
                    s.log_serialized_batches(
                        format!("{}/{name}", v.path()),
                        false,
                        batches.iter().cloned(),
                    )?;
                }
                for (entity, components) in &v.overrides {
                    // At the path of the visualizer the viewer chooses for the entity itself
                    // (its first, whose instruction id is derived from the entity path), so
                    // that neither an `ActiveVisualizers` list nor a `VisualizerInstruction`
                    // need be written: one entity of two components per view and run instead
                    // of two of four (a blueprint component costs ~0.7 kB of a file, in its
                    // chunk and in the file's footer).
                    let entity = EntityPath::from(entity.as_str());
                    let path =
                        bp::ViewContents::blueprint_base_visualizer_path_for_entity(v.id, &entity)
                            .join(&EntityPath::from_single_string(
                                bpc::VisualizerInstructionId::new_deterministic(&entity, 0)
                                    .to_string(),
                            ));
                    s.log_serialized_batches(path, false, components.iter().cloned())?;
                }
            }
        }
        Ok(())
    }
}

/// Numbers the blueprints a process sends (in their store ids), so that a reader of the file
/// can tell which came last, i.e. which the viewer activated last.
static SEQUENCE: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Send the layout rooted at `root` to `rec` and make it the active and default blueprint,
/// with the side panels collapsed and the time panel collapsed to its bar.
pub fn send(rec: &RecordingStream, root: &Node) -> anyhow::Result<()> {
    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .unwrap_or_else(|| "vsasim".into());
    let (bp_rec, storage) = RecordingStreamBuilder::new(app)
        .recording_id(format!(
            "vsasim-blueprint-{}-{}",
            SEQUENCE.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            rerun::external::uuid::Uuid::new_v4()
        ))
        .blueprint()
        .memory()?;
    bp_rec.set_time_sequence("blueprint", 0);
    // The viewer reads a blueprint on its `blueprint` timeline; a wall-clock column in
    // each of its ~450 chunks would only add bytes.
    bp_rec.set_log_time_enabled(false);
    let root = match root {
        Node::View(_) => anyhow::bail!("the blueprint root must be a container"),
        Node::Container(_) => root,
    };
    root.log(&bp_rec)?;
    let root_id = match root {
        Node::Container(c) => c.id,
        Node::View(v) => v.id,
    };
    bp_rec.log(
        "viewport",
        &bp::ViewportBlueprint::new()
            .with_root_container(bpc::RootContainer(root_id.into()))
            .with_auto_layout(false)
            .with_auto_views(false),
    )?;
    for panel in ["blueprint_panel", "selection_panel"] {
        bp_rec.log(
            panel,
            &bp::PanelBlueprint::new().with_state(bpc::PanelState::Collapsed),
        )?;
    }
    bp_rec.log(
        "time_panel",
        &bp::TimePanelBlueprint::new()
            .with_state(bpc::PanelState::Collapsed)
            .with_timeline(bpc::TimelineName("sim_time".into())),
    )?;
    bp_rec.flush_blocking()?;
    let msgs = storage.take();
    let id = msgs
        .first()
        .map(|m| m.store_id().clone())
        .ok_or_else(|| anyhow::anyhow!("the blueprint is empty"))?;
    rec.send_blueprint(
        msgs,
        rerun::external::re_log_types::BlueprintActivationCommand {
            blueprint_id: id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
