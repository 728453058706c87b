-- close(X) for a hinged door: take the handle where it is now and swing the door shut.
local g = goal()
local o = object(g.object)
assert(o, "no such object")
local j = o.joint
assert(j and j.type == "revolute", "close_hinged needs a hinged door")
local h = j.handle
move_to(g.object, h.x, h.y, h.z + 0.05)
move_to(g.object, h.x, h.y, h.z)
grasp()
rotate_about(g.object, j.axis, j.origin, j.lower - j.value, 8)
release()
