# AI2-THOR / ProcTHOR object types -> slim-fg vocabulary classes (knowledge/vocabulary.yaml),
# used by the `procthor` corpus reader (slim_fg.knowledge_base.procthor).
#
#   classes      AI2-THOR type -> canonical vocabulary class, or null: no class of ours (such a
#                type's placements are counted and reported by `slim-fg kb build`, never used).
#                A type missing from this table is treated like null (and reported).
#   receptacles  relation ("On" or "In", quoted: YAML reads a bare On as true) of an object that stands on / in a receptacle of that type: On (tables,
#                counters, beds, desks, seats, shelves) or In (fridge, cabinet, drawer, sink basin,
#                containers). Every receptacle type of receptacles.json must be listed here: an
#                unlisted one is an error (the reader cannot guess On or In).
#   rooms        placement-annotations.json room-score key -> vocabulary room class.
schema_version: 1
classes:
  AlarmClock: clock
  ArmChair: chair
  Bathtub: bathtub
  BathtubBasin: bathtub
  Bed: bed
  Book: book
  Bottle: bottle
  Bowl: bowl
  Cabinet: cabinet
  CellPhone: cell phone
  Chair: chair
  ClothesDryer: washing machine
  CoffeeMachine: coffee machine
  CoffeeTable: coffee table
  CounterTop: counter
  Cup: cup
  Desk: desk
  DeskLamp: lamp
  DiningTable: dining table
  Dresser: cabinet
  Drawer: cabinet
  FloorLamp: lamp
  Fork: fork
  Fridge: fridge
  HandTowel: towel
  HousePlant: potted plant
  ButterKnife: knife
  Knife: knife
  Laptop: laptop
  Microwave: microwave
  Mug: cup
  Pillow: pillow
  Plate: plate
  RemoteControl: remote
  ShelvingUnit: shelf
  Shelf: shelf
  ShowerHead: shower
  SideTable: coffee table   # the vocabulary's phrase "side table" names the coffee table
  Sink: sink
  SinkBasin: sink
  Sofa: sofa
  Spoon: spoon
  Stool: chair
  TVStand: tv stand
  TeddyBear: teddy bear
  Television: tv
  Toaster: toaster
  Toilet: toilet
  Towel: towel
  Vase: vase
  WashingMachine: washing machine
  WineBottle: bottle
  # no vocabulary class (kept explicit so that the report lists them as known gaps)
  Apple: null
  Box: null
  Bread: null
  Desktop: null
  GarbageCan: null
  Kettle: null
  Pot: null
  Pan: null
  Ottoman: null
receptacles:
  ArmChair: "On"
  Bathtub: "In"
  BathtubBasin: "In"
  Bed: "On"
  Bowl: "In"
  Box: "In"
  Cabinet: "In"
  Chair: "On"
  CoffeeMachine: "On"
  CoffeeTable: "On"
  CounterTop: "On"
  Desk: "On"
  DiningTable: "On"
  Drawer: "In"
  Dresser: "On"
  Fridge: "In"
  GarbageCan: "In"
  HandTowelHolder: "On"
  Microwave: "In"
  Ottoman: "On"
  Plate: "On"
  Pot: "In"
  Safe: "In"
  Shelf: "On"
  ShelvingUnit: "On"
  SideTable: "On"
  Sink: "In"
  SinkBasin: "In"
  Sofa: "On"
  Stool: "On"
  TVStand: "On"
  Toilet: "On"
  ToiletPaperHanger: "On"
  TowelHolder: "On"
rooms:
  inKitchens: kitchen
  inLivingRooms: living room
  inBedrooms: bedroom
  inBathrooms: bathroom
