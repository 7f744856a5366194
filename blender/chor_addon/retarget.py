"""chor's dance put back on a copy of the armature it was primed with.

chor dances on its model's skeleton (Kinect v2's 25 joints). The map chor put
the armature on that skeleton with (chor.kinect25_map) names, for most Kinect
joints, the one bone whose head (or end, BONE_End) it sits on. Each such bone
of the copy is turned, frame by frame, so that the paired joints below it lie
where chor's dance has them: two of them fix its rotation, one its swing (its
twist then comes from its parent). Bones chor does not place (fingers,
in-between spine bones) keep their rest pose relative to their parent. The
shallowest paired bone also takes the joint's position. Along a chain of
paired bones the copy holds chor's joints to float precision; where chor's
joint is a blend of several bones (the shoulders' mid point, a synthesised
hand tip) the copy follows the bones it has.
"""
from mathutils import Matrix


def joint_pairs(mapping, names):
    """{source joint: Kinect joint} for the Kinect joints chor places on one source joint alone."""
    pairs = {}
    for kinect, placed in mapping["joints"].items():
        sources, weights = placed["sources"], placed["weights"]
        if len(sources) == 1 and (not weights or weights == [1.0]) and sources[0] in names:
            pairs[sources[0]] = kinect
    return pairs


class Retarget:
    """The copy's pose for each frame of chor's joints (Kinect positions in the armature's own space)."""

    def __init__(self, armature, pairs, kinect_joints):
        self.armature = armature
        self.bones = sorted(armature.pose.bones, key=depth)  # parents before children (stable: a rig's order kept)
        self.kinect = {name: i for i, name in enumerate(kinect_joints)}
        # Each joint's rest position: a bone's head, or for BONE_End its tail (armature space).
        self.rest = {}
        for b in self.bones:
            self.rest[b.name] = b.bone.head_local.copy()
            self.rest[b.name + "_End"] = b.bone.tail_local.copy()
        self.pairs = {j: k for j, k in pairs.items() if j in self.rest}
        self.aims = {b.name: self._aims(b) for b in self.bones}
        self.placed = self._shallowest_paired()

    def _aims(self, bone):
        """Up to two paired joints below the bone, nearest first, on different branches where it can."""
        if bone.name not in self.pairs:
            return []
        found, frontier = [], [(child, child) for child in bone.children]
        if bone.name + "_End" in self.pairs and not bone.children:
            found.append((bone.name + "_End", None))
        while frontier and len(found) < 2:
            step = []
            for b, branch in frontier:
                if b.name in self.pairs:
                    if not any(branch == other for _, other in found):
                        found.append((b.name, branch))
                else:
                    if not b.children and b.name + "_End" in self.pairs:
                        found.append((b.name + "_End", branch))
                    step.extend((c, branch) for c in b.children)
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

    def _rotation(self, name, inherited, at):
        """The bone's armature-space rotation from rest to this frame."""
        aims = self.aims[name]
        head = at(name)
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
        posed, basis = {}, {}
        for b in self.bones:
            rest = b.bone.matrix_local
            parent = b.parent
            if parent is None:
                chained = rest.copy()
            else:
                chained = posed[parent.name] @ parent.bone.matrix_local.inverted() @ rest
            inherited = (chained.to_3x3() @ rest.to_3x3().inverted())
            rotation = self._rotation(b.name, inherited, at) if b.name in self.pairs else inherited
            head = at(b.name) if b.name in self.placed else chained.to_translation()
            posed[b.name] = Matrix.Translation(head) @ (rotation @ rest.to_3x3()).to_4x4()
            local = rest if parent is None else parent.bone.matrix_local.inverted() @ rest
            above = Matrix.Identity(4) if parent is None else posed[parent.name]
            basis[b.name] = local.inverted() @ above.inverted() @ posed[b.name]
        return basis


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
    """A new action on the copy: its bones' quaternions (and the placed bones' locations), frame after frame,
    written into the F-curves at once."""
    import bpy
    keys = {}  # (data path, index) -> [frame, value, frame, value, ...]
    previous = {}
    for k, positions in enumerate(frames_of_positions):
        frame = first_frame + k * step
        for name, basis in retarget.pose(positions).items():
            q = basis.to_quaternion()
            if name in previous:
                q.make_compatible(previous[name])
            previous[name] = q
            path = 'pose.bones["%s"]' % bpy.utils.escape_identifier(name)
            for i, v in enumerate(q):
                keys.setdefault((path + ".rotation_quaternion", i, name), []).extend((frame, v))
            if name in retarget.placed:
                for i, v in enumerate(basis.to_translation()):
                    keys.setdefault((path + ".location", i, name), []).extend((frame, v))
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


