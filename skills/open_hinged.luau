-- open(X) for a hinged door: approach the handle from the front, grasp it, swing the door
-- to 90 % of its range about the hinge, let go. Written in X's frame, so it follows X.
local g = goal()
local o = object(g.object)
assert(o, "no such object")
local j = o.joint
assert(j and j.type == "revolute", "open_hinged needs a hinged door")
local h = j.handle
move_to(g.object, h.x - 0.06, h.y, h.z)
move_to(g.object, h.x, h.y, h.z)
grasp()
rotate_about(g.object, j.axis, j.origin, 0.9 * j.upper - j.value, 8)
release()
