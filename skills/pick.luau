-- pick(X): come down on X from above, grasp it at its centre, lift it 15 cm.
local g = goal()
local o = object(g.object)
assert(o and o.graspable, "pick needs a graspable object")
local top = o.size.z / 2
move_to(g.object, 0, 0, top + 0.08)
move_to(g.object, 0, 0, 0)
grasp()
move_to("world", o.position.x, o.position.y, o.position.z + 0.15)
