"""chor's dance put back on a copy of the armature it was primed with.

chor dances on its model's skeleton (Kinect v2's 25 joints). The map chor put
the armature on that skeleton with (chor.kinect25_map) names, for each Kinect
joint, the one bone whose head (or end, BONE_End) it sits on, or a blend of
several (the eyes' mid point). Frame by frame, each bone of the copy with such
joints below it is turned so that they lie where chor's dance has them, as
seen from its posed head: two of them fix its rotation, one its swing (its
twist then comes from its parent); a bone with none below turns to a blend
below it (the head to the eyes), or keeps its rest pose relative to its parent
(fingers chor does not place). Each paired bone's head then sits on its joint,
and a blend's bones slide together onto theirs: where chor's body differs from
the armature's between two joints (chor keeps one length from the spine to
the neck, the armature's chest bends), a bone slides by the difference (a few
millimetres), and a paired end stretches its bone. So the copy holds every
joint chor places to float precision.
"""
from mathutils import Matrix


def joint_sources(mapping, names):
    """{Kinect joint: [(source joint, weight)]} for the Kinect joints chor places on the armature's joints
    (a bone's head, or BONE_End its tail), with weights; a lone source weighs 1."""
    placed = {}
    for kinect, entry in mapping["joints"].items():
        sources, weights = entry["sources"], entry["weights"] or [1.0] * len(entry["sources"])
        if sources and all(s in names for s in sources):
            placed[kinect] = list(zip(sources, weights))
    return placed


def joint_pairs(mapping, names):
    """{source joint: Kinect joint} for the Kinect joints chor places on one source joint alone."""
    return {sources[0][0]: kinect for kinect, sources in joint_sources(mapping, names).items()
            if len(sources) == 1 and sources[0][1] == 1.0}


def joint_blends(mapping, names):
    """{Kinect joint: [(bone, weight)]} for the Kinect joints chor blends from several bones' heads, weights
    summing to one (the eyes' mid point), so the blend moves as far as each of them does."""
    return {kinect: sources for kinect, sources in joint_sources(mapping, names).items()
            if len(sources) > 1 and abs(sum(w for _, w in sources) - 1) < 1e-6
            and not any(s.endswith("_End") for s, _ in sources)}


class Retarget:
    """The copy's pose for each frame of chor's joints (Kinect positions in the armature's own space)."""

    def __init__(self, armature, pairs, kinect_joints, blends=None):
        self.armature = armature
        self.bones = sorted(armature.pose.bones, key=depth)  # parents before children (stable: a rig's order kept)
        self.kinect = {name: i for i, name in enumerate(kinect_joints)}
        # Each joint's rest position: a bone's head, or for BONE_End its tail (armature space).
        self.rest = {}
        for b in self.bones:
            self.rest[b.name] = b.bone.head_local.copy()
            self.rest[b.name + "_End"] = b.bone.tail_local.copy()
        self.pairs = {j: k for j, k in pairs.items() if j in self.rest}  # joint (or blend) -> Kinect joint
        # Blends of sibling bones' heads (the eyes under the head, the collars under the chest): an aim for
        # a bone with no paired joint below, and where they miss chor's joint, their bones slide together.
        self.blends, self.blend_of, self.anchored = {}, {}, {}
        for kinect, sources in (blends or {}).items():
            bones = [armature.pose.bones[s] for s, _ in sources]
            if all(b.parent is not None and b.parent == bones[0].parent for b in bones):
                key = "blend:" + kinect
                self.blends[key] = sources
                self.rest[key] = sum((self.rest[s] * w for s, w in sources), self.rest[sources[0][0]] * 0)
                self.pairs[key] = kinect
                self.blend_of.update({s: key for s, _ in sources})
                self.anchored.setdefault(bones[0].parent.name, []).append(key)
        self.aims = {b.name: self._aims(b) for b in self.bones}
        self.placed = self._shallowest_paired()  # they move the body: the root, or the bones nearest it chor places
        self.slide = {}  # paired bone -> the largest distance its head moved off its parent's chain (metres)
        self.stretch = {}  # leaf bone -> the largest change of its length to reach its paired end (ratio - 1)

    def _aims(self, bone):
        """Up to two paired joints below the bone, nearest first, on different branches where it can; without
        any, the blends below it (the head turns to the eyes' mid point)."""
        return self._below(bone, blends=False) or self._below(bone, blends=True)

    def _below(self, bone, blends):
        def at(b):  # the joints chor places at bone b (a paired one ends its branch's search)
            if blends:
                return self.anchored.get(b.name, [])
            if b is not bone and b.name in self.pairs:
                return [b.name]
            return [b.name + "_End"] if not b.children and b.name + "_End" in self.pairs else []
        found, frontier = [], [(bone, None)]
        while frontier and len(found) < 2:
            step = []
            for b, branch in frontier:
                joints = at(b)
                found.extend((j, branch) for j in joints
                             if branch is None or not any(branch == other for _, other in found))
                if blends or not joints:
                    step.extend((child, branch or child) for child in b.children)
            frontier = step
        return [joint for joint, _ in found[:2]]

    def _shallowest_paired(self):
        placed = set()
        for b in self.bones:
            parent, above = b.parent, False
            while parent is not None:
                above = above or parent.name in self.pairs
                parent = parent.parent
            if b.name in self.pairs and not above:
                placed.add(b.name)
        return placed

    def _rotation(self, name, head, inherited, at):
        """The bone's armature-space rotation from rest to this frame, its head posed at head."""
        aims = self.aims[name]
        a = [self.rest[j] - self.rest[name] for j in aims]
        b = [at(j) - head for j in aims]
        if len(aims) == 2 and a[0].cross(a[1]).length > 1e-9 and b[0].cross(b[1]).length > 1e-9:
            return frame_of(b[0], b[1]) @ frame_of(a[0], a[1]).inverted()
        if aims:
            swung = inherited @ a[0]
            return swung.rotation_difference(b[0]).to_matrix() @ inherited
        return inherited

    def pose(self, positions):
        """{bone: basis Matrix} for one frame of Kinect positions (list of Vectors, armature space)."""
        at = lambda joint: positions[self.kinect[self.pairs[joint]]]  # noqa: E731
        posed, basis, shifts = {}, {}, {}
        for b in self.bones:
            rest = b.bone.matrix_local
            parent = b.parent
            if parent is None:
                chained = rest.copy()
            else:
                chained = posed[parent.name] @ parent.bone.matrix_local.inverted() @ rest
            inherited = (chained.to_3x3() @ rest.to_3x3().inverted())
            head = chained.to_translation()
            if b.name in self.pairs:
                slid = (at(b.name) - head).length
                head = at(b.name)
                self.slide[b.name] = max(self.slide.get(b.name, 0.0), slid)
            elif b.name in self.blend_of:  # siblings whose blend is chor's joint slide onto it together
                shift = shifts.get(self.blend_of[b.name]) or self._blend_shift(self.blend_of[b.name], posed, at)
                shifts[self.blend_of[b.name]] = shift
                head = head + shift
                self.slide[b.name] = max(self.slide.get(b.name, 0.0), shift.length)
            rotation = self._rotation(b.name, head, inherited, at)
            shape = rotation @ rest.to_3x3()
            if b.name + "_End" in self.pairs and not b.children:  # a leaf reaches its paired end
                ratio = (at(b.name + "_End") - head).length / max(b.bone.length, 1e-12)
                self.stretch[b.name] = max(self.stretch.get(b.name, 0.0), abs(ratio - 1))
                shape = shape @ Matrix.Diagonal((1.0, ratio, 1.0))
            posed[b.name] = Matrix.Translation(head) @ shape.to_4x4()
            # A bone's pose is in its parent's space, the parent's stretch left out (a leaf has no children).
            local = rest if parent is None else parent.bone.matrix_local.inverted() @ rest
            above = Matrix.Identity(4) if parent is None else posed[parent.name]
            basis[b.name] = local.inverted() @ above.inverted() @ posed[b.name]
        return basis

    def _blend_shift(self, key, posed, at):
        """How far a blend's sibling bones, as their parent holds them, are from chor's joint."""
        parent = self.armature.pose.bones[self.blends[key][0][0]].parent
        to_posed = posed[parent.name] @ parent.bone.matrix_local.inverted()
        blended = sum(((to_posed @ self.rest[s]) * w for s, w in self.blends[key]), self.rest[key] * 0)
        return at(key) - blended

    def moved(self, slide=1e-5, stretch=1e-4):
        """The bones whose head moves off its chain (location keys) and the leaves that stretch (scale keys):
        more than 0.01 mm (in metres' units), more than 0.01 %; less is float32's noise, not worth a curve."""
        return ({name for name, d in self.slide.items() if d > slide or name in self.placed},
                {name for name, r in self.stretch.items() if r > stretch})

    def largest_slide(self):
        """The farthest a bone below the placed ones slid (metres), and the most a leaf stretched (ratio - 1)."""
        slides = [d for name, d in self.slide.items() if name not in self.placed]
        return max(slides, default=0.0), max(self.stretch.values(), default=0.0)


def depth(bone):
    """Bones above it."""
    n, parent = 0, bone.parent
    while parent is not None:
        n, parent = n + 1, parent.parent
    return n


def frame_of(a, b):
    """An orthonormal frame (columns) from a first direction and a second one in its plane."""
    x = a.normalized()
    z = x.cross(b).normalized()
    y = z.cross(x)
    return Matrix((x, y, z)).transposed()


def key_copy(copy, retarget, frames_of_positions, first_frame, step):
    """A new action on the copy: its bones' quaternions (and the root's and any sliding bone's locations,
    any stretching leaf's scale), frame after frame, written into the F-curves at once."""
    import bpy
    poses = [retarget.pose(positions) for positions in frames_of_positions]
    sliding, stretching = retarget.moved()
    keys = {}  # (data path, index, group) -> [frame, value, frame, value, ...]
    previous = {}
    for k, pose in enumerate(poses):
        frame = first_frame + k * step
        for name, basis in pose.items():
            location, q, scale = basis.decompose()
            if name in previous:
                q.make_compatible(previous[name])
            previous[name] = q
            path = 'pose.bones["%s"]' % bpy.utils.escape_identifier(name)
            channels = [(".rotation_quaternion", q)]
            if name in sliding:
                channels.append((".location", location))
            if name in stretching:
                channels.append((".scale", scale))
            for channel, values in channels:
                for i, v in enumerate(values):
                    keys.setdefault((path + channel, i, name), []).extend((frame, v))
    for pb in copy.pose.bones:
        pb.rotation_mode = "QUATERNION"
    copy.animation_data_create()
    action = bpy.data.actions.new(copy.name + "Action")
    copy.animation_data.action = action
    for (path, index, group), values in keys.items():
        curve = action.fcurves.new(path, index=index, action_group=group)
        curve.keyframe_points.add(len(values) // 2)
        curve.keyframe_points.foreach_set("co", values)
        curve.update()
    return action
