"""chor in Blender: continue the selected armature's dance with a trained
chor model, or dance a partner for it, as new armatures keyed at the scene's
rate. Install the zip scripts/blender-addon.sh builds (Edit > Preferences >
Add-ons > Install), set the chor folder in its preferences, and find the
panel in the 3D view's sidebar (N), tab chor.
"""
import os
import tempfile

import bpy

from . import armature as rig
from . import retarget
from . import runner

bl_info = {
    "name": "chor",
    "author": "chor",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > chor",
    "description": "Continue an armature's dance, or dance a partner for it, with a trained chor model",
    "category": "Animation",
}

try:
    from . import _defaults  # written by scripts/blender-addon.sh: the chor folder it was built from
    DEFAULT_ROOT = _defaults.CHOR_ROOT
except ImportError:
    DEFAULT_ROOT = ""


class ChorPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__
    root: bpy.props.StringProperty(name="chor folder", subtype="DIR_PATH", default=DEFAULT_ROOT,
                                   description="The chor checkout: its build/python module, or build/chor")
    use_module: bpy.props.BoolProperty(name="Use the Python module", default=True,
                                       description="Run chor in Blender's Python where it loads (else the chor program)")

    def draw(self, context):
        self.layout.prop(self, "root")
        self.layout.prop(self, "use_module")


class ChorSettings(bpy.types.PropertyGroup):
    model: bpy.props.StringProperty(name="Model", subtype="DIR_PATH", description="A run folder from chor train")
    use_range: bpy.props.BoolProperty(name="Frame range", default=False,
                                      description="Prime with these frames of the action, not all of it")
    first: bpy.props.IntProperty(name="First", default=1)
    last: bpy.props.IntProperty(name="Last", default=250)
    frames: bpy.props.IntProperty(name="Frames", default=300, min=1, max=1000000,
                                  description="Frames to generate, at the model's rate")
    variations: bpy.props.IntProperty(name="Variations", default=1, min=1, max=64)
    seed: bpy.props.IntProperty(name="Seed", default=1, min=0)
    onto: bpy.props.EnumProperty(
        name="Onto", default="COPY",
        items=[("COPY", "A copy of the armature", "Each result on a copy of the selected armature, its bones turned "
                "to chor's joints (needs chor's Python module in Blender)"),
               ("MODEL", "The model's skeleton", "Each result as chor's own BVH of the model's skeleton, through "
                "Blender's BVH importer: chor's joints exactly")])
    progress: bpy.props.FloatProperty(name="Progress", default=0, min=0, max=1, subtype="FACTOR")
    status: bpy.props.StringProperty(name="Status", default="")
    fit: bpy.props.StringProperty(name="Fit", default="")  # how the copies' bones moved to hold chor's joints


def preferences(context):
    return context.preferences.addons[__package__].preferences


def prime_of(context, arm, settings):
    """The armature's frames as chor's prime: (names, parents, frames, fps, name)."""
    scene = context.scene
    first, last = (settings.first, settings.last) if settings.use_range else rig.action_range(arm, scene)
    if last <= first:
        raise ValueError("the frame range %d-%d holds no movement" % (first, last))
    names, parents, frames = rig.sample_positions(scene, arm, first, last)
    return (names, parents, frames, rig.frame_rate(scene), bpy.path.clean_name(arm.name)), first, last


def keyed_copies(context, job, source, first_frame):
    """Each result on a copy of the source armature, keyed from first_frame at the scene's rate, and a note of
    how far its bones slid and stretched to hold chor's joints."""
    scene = context.scene
    pairs = retarget.joint_pairs(job.mapping, job.prime[0])
    blends = retarget.joint_blends(job.mapping, job.prime[0])
    step = rig.frame_rate(scene) / job.model_fps
    from_chor = rig.to_chor_axes().inverted()
    made, fits = [], [(0.0, 0.0)]
    for k, dance in enumerate(job.dances):
        copy = source.copy()
        copy.data = source.data.copy()
        copy.animation_data_clear()
        copy.name = "%s.%s%d" % (source.name, "partner" if job.kind == "partner" else "var", k + 1)
        for collection in source.users_collection:
            collection.objects.link(copy)
        copy.select_set(False)
        into = copy.matrix_world.inverted() @ from_chor
        metres = scene.unit_settings.scale_length
        frames = [[into @ (rig.Vector(p) / metres) for p in frame] for frame in dance.tolist()]
        onto = retarget.Retarget(copy, pairs, job.kinect_joints, blends)
        retarget.key_copy(copy, onto, frames, first_frame, step)
        made.append(copy)
        fits.append(onto.largest_slide())
    context.view_layer.objects.active = source
    slide, stretch = (max(each) for each in zip(*fits))
    return made, "bones slide %.1f mm, ends stretch %.1f %% at most" % (
        slide * scene.unit_settings.scale_length * 1000, stretch * 100)


def keyed_armatures(context, job, source, first_frame):
    """Each result's BVH as a new armature, keyed from first_frame at the
    scene's rate, beside the source in the scene."""
    made = []
    for path in job.bvh_files:
        new = rig.import_bvh(path, first_frame)
        new.name = "%s.%s" % (source.name, os.path.splitext(os.path.basename(path))[0].split("-")[-1])
        made.append(new)
    context.view_layer.objects.active = source
    return made, ""


class CHOR_OT_generate(bpy.types.Operator):
    """Continue the selected armature's action with the model (a partner model: dance a partner for it)"""
    bl_idname = "chor.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    _timer = None
    _job = None

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "ARMATURE"

    def _start(self, context):
        settings = context.scene.chor
        settings.fit = ""
        prefs = preferences(context)
        self._source = context.active_object
        prime, self._first, self._last = prime_of(context, self._source, settings)
        self._folder = tempfile.mkdtemp(prefix="chor-blender-")
        self._job = runner.Job(bpy.path.abspath(prefs.root), bpy.path.abspath(settings.model), prime,
                               settings.frames, settings.variations, settings.seed, self._folder, prefs.use_module)

    def _finish(self, context):
        settings = context.scene.chor
        if self._job.error:
            settings.status = "chor: " + self._job.error
            self.report({"ERROR"}, settings.status)
            return {"CANCELLED"}
        # A continuation follows the phrase; a partner dances beside it, from its first frame.
        partner = self._job.kind == "partner"
        first = self._first if partner else self._last + 1
        onto_copy = settings.onto == "COPY" and self._job.mapping is not None
        made, fitted = (keyed_copies if onto_copy else keyed_armatures)(context, self._job, self._source, first)
        settings.progress = 1
        settings.status = "%d %s from frame %d (chor %s%s)" % (
            len(made), "partner(s)" if partner else "continuation(s)", first, self._job.via,
            "" if onto_copy or settings.onto == "MODEL" else "; on the model's skeleton: a copy needs chor's module")
        settings.fit = fitted
        self.report({"INFO"}, settings.status + (": " + fitted if fitted else ""))
        return {"FINISHED"}

    def execute(self, context):  # blocking: blender -b, scripts
        try:
            self._start(context)
        except (ValueError, RuntimeError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self._job._run_catching()
        return self._finish(context)

    def invoke(self, context, event):  # the UI: chor on a thread, the panel shows its progress
        if bpy.app.background:
            return self.execute(context)
        try:
            self._start(context)
        except (ValueError, RuntimeError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        context.scene.chor.status = "generating..."
        self._job.start()
        self._timer = context.window_manager.event_timer_add(0.2, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.scene.chor.progress = self._job.progress
        for area in context.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
        if not self._job.done.is_set():
            return {"RUNNING_MODAL"}
        context.window_manager.event_timer_remove(self._timer)
        return self._finish(context)


class CHOR_PT_panel(bpy.types.Panel):
    bl_label = "chor"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "chor"
    bl_ui_units_x = 14  # as a popover (wm.call_panel), wide enough for its status line

    def draw(self, context):
        settings = context.scene.chor
        layout = self.layout
        layout.prop(settings, "model")
        arm = context.active_object
        layout.label(text="Prime: %s" % (arm.name if arm and arm.type == "ARMATURE" else "select an armature"))
        layout.prop(settings, "use_range")
        if settings.use_range:
            row = layout.row(align=True)
            row.prop(settings, "first")
            row.prop(settings, "last")
        kind = None
        try:
            kind = runner.model_kind(bpy.path.abspath(settings.model)) if settings.model else None
        except ValueError:
            layout.label(text="not a chor run folder", icon="ERROR")
        if kind != "partner":
            layout.prop(settings, "frames")
        layout.prop(settings, "variations")
        layout.prop(settings, "seed")
        layout.prop(settings, "onto")
        label = "Dance a partner for this armature" if kind == "partner" else "Generate"
        layout.operator(CHOR_OT_generate.bl_idname, text=label, icon="ARMATURE_DATA")
        if settings.status:
            layout.prop(settings, "progress", text="")
            layout.label(text=settings.status)
            if settings.fit:
                layout.label(text=settings.fit)


classes = (ChorPreferences, ChorSettings, CHOR_OT_generate, CHOR_PT_panel)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.chor = bpy.props.PointerProperty(type=ChorSettings)


def unregister():
    del bpy.types.Scene.chor
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
