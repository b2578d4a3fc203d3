"""Render and Object Properties panels, shown only while SDF Displace is the engine."""
import bpy

ENGINE = "SDF_DISPLACE"
NOISE_OPS = {"fbm", "ridged", "cells"}
OCTAVE_OPS = {"fbm", "ridged"}


class _EnginePanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES

    def split_layout(self):
        """The layout with labels left of the values, as Blender's own render panels."""
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        return layout


class SDF_DISPLACE_PT_displacement(_EnginePanel, bpy.types.Panel):
    bl_label = "Displacement"

    def draw(self, context):
        s = context.scene.sdf_displace
        layout = self.split_layout()
        layout.prop(s, "op")
        col = layout.column()
        col.active = s.op != "none"
        col.prop(s, "scale")
        col.prop(s, "freq")
        row = col.row(heading="Offset")
        row.prop(s, "use_auto_offset", text="Automatic")
        sub = col.column()
        sub.active = not s.use_auto_offset
        sub.prop(s, "offset")
        if s.op in OCTAVE_OPS:
            col.prop(s, "octaves")
            col.prop(s, "lacunarity")
            col.prop(s, "gain")
        if s.op in NOISE_OPS:
            col.prop(s, "noise_seed")


def _material_displacements():
    """Names of the materials with a true displacement (Material Output > Displacement, method
    Displacement or Both), at most a few: the panel says they take over from the operator."""
    from . import displacement_material

    names = []
    for mat in bpy.data.materials:
        if mat.users and displacement_material.has_true_displacement(mat):
            names.append(mat.name)
    return names


class SDF_DISPLACE_PT_material_displacement(_EnginePanel, bpy.types.Panel):
    """Materials' own displacement (Cycles' Displacement node): surface space, the maps' heights."""
    bl_label = "Material Displacement"
    bl_parent_id = "SDF_DISPLACE_PT_displacement"

    def draw(self, context):
        s = context.scene.sdf_displace
        layout = self.split_layout()
        names = _material_displacements()
        col = layout.column(align=True)
        if names:
            col.label(text="%d material%s displace%s: %s" % (len(names), "s" if len(names) > 1 else "",
                                                            "" if len(names) > 1 else "s", ", ".join(names[:3])
                                                            + (", ..." if len(names) > 3 else "")), icon="INFO")
            col.label(text="Their meshes move along the normal; the operator above is off")
        else:
            col.label(text="No material has true displacement (Displacement method", icon="INFO")
            col.label(text="Displacement or Both): the operator above applies")
        layout.prop(s, "height_bake_resolution")


class SDF_DISPLACE_PT_primitives(_EnginePanel, bpy.types.Panel):
    bl_label = "Primitives"
    bl_parent_id = "SDF_DISPLACE_PT_displacement"

    def draw(self, context):
        s = context.scene.sdf_displace
        layout = self.split_layout()
        layout.prop(s, "mode")
        col = layout.column()
        col.active = s.mode == "sdf"
        col.prop(s, "de")
        layout.prop(s, "smooth_shading")


class SDF_DISPLACE_PT_sampling(_EnginePanel, bpy.types.Panel):
    bl_label = "Sampling"

    def draw(self, context):
        s = context.scene.sdf_displace
        layout = self.split_layout()
        col = layout.column(align=True)
        col.prop(s, "samples")
        col.prop(s, "viewport_samples")
        col.prop(s, "bounces")
        layout.prop(s, "seed")
        layout.prop(s, "time_limit")


class SDF_DISPLACE_PT_film(_EnginePanel, bpy.types.Panel):
    bl_label = "Film"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        s = context.scene.sdf_displace
        layout = self.split_layout()
        layout.prop(s, "exposure")
        col = layout.column(align=True)
        col.prop(s, "filter_type")
        col.prop(s, "filter_width")
        layout.prop(context.scene.render, "film_transparent", text="Transparent")


class SDF_DISPLACE_PT_passes(_EnginePanel, bpy.types.Panel):
    """View Layer > Passes: the passes the renderer's kernel computes, with Cycles' names."""
    bl_label = "Passes"
    bl_context = "view_layer"

    def draw(self, context):
        vl = context.view_layer
        layout = self.split_layout()
        col = layout.column(heading="Data", align=True)
        col.prop(vl, "use_pass_combined")
        col.prop(vl, "use_pass_z")
        col.prop(vl, "use_pass_mist")
        col.prop(vl, "use_pass_position")
        col.prop(vl, "use_pass_normal")
        col = layout.column(heading="Indexes", align=True)
        col.prop(vl, "use_pass_object_index")
        col.prop(vl, "use_pass_material_index")
        col = layout.column(heading="Light", align=True)
        col.prop(vl, "use_pass_emit", text="Emission")
        layout.prop(vl.sdf_displace, "use_denoising_passes")


class SDF_DISPLACE_PT_mist(_EnginePanel, bpy.types.Panel):
    """World > Mist Pass: where the Mist pass goes from 0 to 1 (shown while the pass is on)."""
    bl_label = "Mist Pass"
    bl_context = "world"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.world is not None and context.view_layer.use_pass_mist

    def draw(self, context):
        mist = context.world.mist_settings
        layout = self.split_layout()
        col = layout.column(align=True)
        col.prop(mist, "start")
        col.prop(mist, "depth")
        layout.prop(mist, "falloff")


class SDF_DISPLACE_PT_performance(_EnginePanel, bpy.types.Panel):
    bl_label = "Performance"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        rd = context.scene.render
        layout = self.split_layout()
        layout.prop(rd, "threads_mode")
        sub = layout.column()
        sub.enabled = rd.threads_mode == "FIXED"
        sub.prop(rd, "threads")
        layout.prop(context.scene.sdf_displace, "strategy")
        layout.prop(context.scene.sdf_displace, "compact_shell")
        layout.prop(context.scene.sdf_displace, "lazy_build")
        layout.prop(context.scene.sdf_displace, "build_cache_mb", text="Build Cache (MB)")


class SDF_DISPLACE_PT_compare(_EnginePanel, bpy.types.Panel):
    bl_label = "Compare with Cycles"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        s = context.scene.sdf_displace
        layout = self.split_layout()
        layout.prop(s, "cycles_adaptive")
        col = layout.column()
        if s.cycles_adaptive:
            col.prop(s, "cycles_dicing_rate")
        else:
            col.prop(s, "cycles_subdivision")
        col.prop(s, "cycles_subdivision_type")
        layout.prop(s, "cycles_interpolated_normals")
        layout.prop(s, "cycles_samples")
        layout.prop(s, "compare_dir")
        layout.operator("sdf_displace.compare_cycles", icon="IMAGE_REFERENCE")


class SDF_DISPLACE_PT_object(_EnginePanel, bpy.types.Panel):
    bl_label = "SDF Displace"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        ob = context.object
        return super().poll(context) and ob is not None and ob.type in {"MESH", "CURVE", "SURFACE", "FONT", "META"}

    def draw(self, context):
        layout = self.split_layout()
        layout.prop(context.object.sdf_displace, "displace")


def draw_device(self, context):
    """The Device menu under Render Engine, where Cycles draws its own."""
    if context.engine != ENGINE:
        return
    layout = self.layout
    layout.use_property_split = True
    layout.use_property_decorate = False
    s = context.scene.sdf_displace
    layout.prop(s, "device")
    compiled = _compiled_devices()
    if compiled is not None and s.device not in compiled:
        layout.label(text="Not in this build of sdfdisplace", icon="ERROR")


def _compiled_devices():
    """The native module's devices, or None when it cannot be loaded (the engine reports why)."""
    from . import engine
    try:
        return set(engine.native().compiled_devices())
    except (ImportError, AttributeError):
        return None


classes = (SDF_DISPLACE_PT_displacement, SDF_DISPLACE_PT_material_displacement, SDF_DISPLACE_PT_primitives,
           SDF_DISPLACE_PT_sampling,
           SDF_DISPLACE_PT_film, SDF_DISPLACE_PT_passes, SDF_DISPLACE_PT_mist, SDF_DISPLACE_PT_performance,
           SDF_DISPLACE_PT_compare, SDF_DISPLACE_PT_object)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.RENDER_PT_context.append(draw_device)


def unregister():
    bpy.types.RENDER_PT_context.remove(draw_device)
    _unregister_classes()
