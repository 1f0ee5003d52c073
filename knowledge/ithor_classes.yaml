# AI2-THOR hand-built scenes (knowledge/corpus/ithor/placements.csv) -> slim-fg vocabulary, used by
# the `ithor` corpus reader (slim_fg.knowledge_base.placement_counts).
#
# Object and receptacle types are AI2-THOR's, the same names as ProcTHOR's tables: they map through
# knowledge/procthor_classes.yaml (`classes`, and `receptacles` for On / In). This file maps the
# `room` column (the iTHOR group's room type; empty for the RoboTHOR apartments: no room).
schema_version: 1
rooms:
  Kitchen: kitchen
  LivingRoom: living room
  Bedroom: bedroom
  Bathroom: bathroom
