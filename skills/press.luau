-- press(X): come down on the button X from above, push 1.5 cm into it, come back up.
local g = goal()
local o = object(g.object)
assert(o and o.button, "press needs a button")
local top = o.size.z / 2
move_to(g.object, 0, 0, top + 0.05)
move_to(g.object, 0, 0, top - 0.015)
move_to(g.object, 0, 0, top + 0.05)
