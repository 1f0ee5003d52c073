# ProcTHOR room types (houses' rooms[].roomType) -> slim-fg vocabulary room classes
# (knowledge/vocabulary.yaml), used by `slim-fg scene import --format procthor`
# (slim_fg.scene.procthor). A house whose room type is missing here is refused with a message
# naming the room; the 150 houses of ../shared/homes/procthor use these four.
schema_version: 1
rooms:
  Kitchen: kitchen
  LivingRoom: living room
  Bedroom: bedroom
  Bathroom: bathroom
