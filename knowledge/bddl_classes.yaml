# BEHAVIOR-1K activity definitions (knowledge/corpus/bddl/placements.csv, WordNet synsets as BDDL
# spells them) -> slim-fg vocabulary, used by the `bddl` corpus reader
# (slim_fg.knowledge_base.placement_counts). Only synsets that genuinely name a class are mapped
# (the vocabulary's own phrases decide: "mug" and "teacup" are cup phrases, "glass" a wine-glass
# phrase, "stool" and "armchair" chair phrases, "bookcase" a shelf phrase, "stove" an oven
# phrase, "washer" / "dryer" washing-machine phrases, "drawer" a cabinet phrase). A synset missing
# from `classes` (floor.n.01, tupperware.n.01, ...) has no class: its placements are counted and
# listed by `slim-fg -v kb build`, never used. The relation is in the data (ontop -> On, inside -> In).
schema_version: 1
classes:
  # objects
  cup.n.01: cup
  mug.n.04: cup
  coffee_cup.n.01: cup
  teacup.n.02: cup
  laptop.n.01: laptop
  computer.n.01: laptop        # the vocabulary's phrase "computer" names the laptop
  coffee_maker.n.01: coffee machine
  plate.n.04: plate
  platter.n.01: plate
  saucer.n.02: plate
  bowl.n.01: bowl
  mixing_bowl.n.01: bowl
  book.n.02: book
  notebook.n.01: book
  textbook.n.01: book
  paperback_book.n.01: book
  comic_book.n.01: book
  bottle.n.01: bottle
  water_bottle.n.01: bottle
  wine_bottle.n.01: bottle
  beer_bottle.n.01: bottle
  wineglass.n.01: wine glass
  water_glass.n.02: wine glass
  beer_glass.n.01: wine glass
  tablefork.n.01: fork
  knife.n.01: knife
  table_knife.n.01: knife
  carving_knife.n.01: knife
  tablespoon.n.02: spoon
  teaspoon.n.02: spoon
  wooden_spoon.n.02: spoon
  keyboard.n.01: keyboard
  mouse.n.04: mouse
  monitor.n.04: tv
  pillow.n.01: pillow
  towel.n.01: towel
  hand_towel.n.01: towel
  bath_towel.n.01: towel
  dishtowel.n.01: towel
  toothbrush.n.01: toothbrush
  teddy.n.01: teddy bear
  vase.n.01: vase
  pot_plant.n.01: potted plant
  table_lamp.n.01: lamp
  lamp.n.02: lamp
  toaster.n.02: toaster
  # supports
  countertop.n.01: counter
  electric_refrigerator.n.01: fridge
  cabinet.n.01: cabinet
  drawers.n.01: cabinet
  wardrobe.n.01: cabinet
  table.n.02: table
  tabletop.n.01: table
  breakfast_table.n.01: table
  console_table.n.01: table
  coffee_table.n.01: coffee table
  desk.n.01: desk
  sink.n.01: sink
  bookcase.n.01: shelf
  shelf.n.01: shelf
  oven.n.01: oven
  stove.n.01: oven
  clothes_dryer.n.01: washing machine
  washer.n.03: washing machine
  dishwasher.n.01: dishwasher
  sofa.n.01: sofa
  stool.n.01: chair
  chair.n.01: chair
  bench.n.01: bench
  bed.n.01: bed
  toilet.n.02: toilet
  bathtub.n.01: bathtub
rooms:
  kitchen: kitchen
  living_room: living room
  bedroom: bedroom
  bathroom: bathroom
  dining_room: dining room
  private_office: office
  shared_office: office
  corridor: hallway
  entryway: hallway
