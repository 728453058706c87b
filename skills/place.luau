-- place(X, T): carry X over the middle of T and let go just above its top, or inside it if T is a
-- container that is open (a closed door or drawer gets X on top).
local g = goal()
local x = object(g.object)
local t = object(g.target)
assert(x and t, "place needs an object and a target")
local half = x.size.z / 2
local open = (t.joint == nil) or (t.joint.value - t.joint.lower >= 0.5 * (t.joint.upper - t.joint.lower))
local z
if t.container and open then
  z = -t.size.z / 2 + 0.01 + half + 0.005
else
  z = t.size.z / 2 + half + 0.005
end
move_to(g.target, 0, 0, t.size.z / 2 + half + 0.1)
move_to(g.target, 0, 0, z)
release()
move_to(g.target, 0, 0, t.size.z / 2 + half + 0.1)
