# slim-fg vocabulary: the classes the knowledge base, the scenes and the search know.
#
# Each class has
#   name        canonical name (lower case, words separated by one space)
#   category    object | room
#   size_class  small | mid | large  (drives the detector's effective range: 2.5 / 4 / 5 m)
#   size_m      typical axis-aligned size [x, y, z] in metres (width, depth, height)
#   movable     true for objects people carry around (larger prediction noise in the belief)
#   phrases     every phrase that names the class in text, singular and plural, synonyms;
#               the canonical name is always a phrase too. Matching is case-insensitive,
#               whole-word and longest-phrase-first ("coffee table" wins over "table").
#
# The paper's 9 objects and 4 rooms come first, then the common household classes of
# COCO and VirtualHome.
schema_version: 1
classes:
  # --- the paper's landmarks and targets -------------------------------------------
  - {name: sofa, category: object, size_class: large, size_m: [2.0, 0.9, 0.85], movable: false,
     phrases: [sofa, sofas, couch, couches, settee, settees, loveseat, loveseats]}
  - {name: coffee table, category: object, size_class: mid, size_m: [1.1, 0.6, 0.45], movable: false,
     phrases: [coffee table, coffee tables, living room table, living-room table, end table, end tables, side table, side tables]}
  - {name: sink, category: object, size_class: mid, size_m: [0.8, 0.55, 0.9], movable: false,
     phrases: [sink, sinks, basin, basins, washbasin, washbasins, wash basin]}
  - {name: fridge, category: object, size_class: large, size_m: [0.8, 0.75, 1.8], movable: false,
     phrases: [fridge, fridges, refrigerator, refrigerators, freezer, freezers]}
  - {name: bed, category: object, size_class: large, size_m: [2.0, 1.6, 0.6], movable: false,
     phrases: [bed, beds, double bed, single bed, bunk bed]}
  - {name: desk, category: object, size_class: mid, size_m: [1.4, 0.7, 0.75], movable: false,
     phrases: [desk, desks, writing desk, office desk, computer desk]}
  - {name: coffee machine, category: object, size_class: small, size_m: [0.3, 0.35, 0.4], movable: true,
     phrases: [coffee machine, coffee machines, coffee maker, coffee makers, coffeemaker, coffeemakers, espresso machine, espresso machines, coffee pot, coffeepot]}
  - {name: laptop, category: object, size_class: small, size_m: [0.35, 0.25, 0.03], movable: true,
     phrases: [laptop, laptops, laptop computer, laptop computers, notebook computer, computer, computers]}
  - {name: cup, category: object, size_class: small, size_m: [0.09, 0.09, 0.11], movable: true,
     phrases: [cup, cups, mug, mugs, coffee cup, coffee cups, coffee mug, coffee mugs, teacup, teacups, tea cup, tea cups]}
  # --- the paper's rooms and other rooms --------------------------------------------
  - {name: kitchen, category: room, size_class: large, size_m: [4.0, 3.5, 2.5], movable: false,
     phrases: [kitchen, kitchens, kitchenette]}
  - {name: living room, category: room, size_class: large, size_m: [5.0, 4.5, 2.5], movable: false,
     phrases: [living room, living rooms, livingroom, lounge, sitting room, family room]}
  - {name: bedroom, category: room, size_class: large, size_m: [4.0, 4.0, 2.5], movable: false,
     phrases: [bedroom, bedrooms, bed room, guest room, hotel room]}
  - {name: bathroom, category: room, size_class: large, size_m: [2.5, 2.5, 2.5], movable: false,
     phrases: [bathroom, bathrooms, restroom, restrooms, washroom, toilet room, lavatory]}
  - {name: dining room, category: room, size_class: large, size_m: [4.0, 4.0, 2.5], movable: false,
     phrases: [dining room, dining rooms, dining area]}
  - {name: office, category: room, size_class: large, size_m: [3.5, 3.5, 2.5], movable: false,
     phrases: [office, offices, home office, work room, cubicle]}
  - {name: hallway, category: room, size_class: large, size_m: [4.0, 1.5, 2.5], movable: false,
     phrases: [hallway, hallways, hall, corridor, corridors, entryway, foyer]}
  # --- furniture and appliances ------------------------------------------------------
  - {name: table, category: object, size_class: mid, size_m: [1.2, 0.8, 0.75], movable: false,
     phrases: [table, tables, tabletop, table top, kitchen table, kitchen tables, wooden table]}
  - {name: dining table, category: object, size_class: mid, size_m: [1.6, 0.9, 0.75], movable: false,
     phrases: [dining table, dining tables, dinner table, dinner tables]}
  - {name: chair, category: object, size_class: mid, size_m: [0.5, 0.5, 0.9], movable: false,
     phrases: [chair, chairs, office chair, office chairs, armchair, armchairs, stool, stools, recliner]}
  - {name: bench, category: object, size_class: mid, size_m: [1.2, 0.4, 0.45], movable: false,
     phrases: [bench, benches]}
  - {name: tv, category: object, size_class: mid, size_m: [1.1, 0.1, 0.65], movable: false,
     phrases: [tv, tvs, television, televisions, television set, tv set, flat screen, monitor, monitors, screen]}
  - {name: tv stand, category: object, size_class: mid, size_m: [1.4, 0.45, 0.45], movable: false,
     phrases: [tv stand, tv stands, television stand, tv bench, tv cabinet, entertainment center]}
  - {name: shelf, category: object, size_class: mid, size_m: [1.0, 0.35, 1.8], movable: false,
     phrases: [shelf, shelves, shelving, bookshelf, bookshelves, bookcase, bookcases]}
  - {name: cabinet, category: object, size_class: mid, size_m: [0.9, 0.5, 0.9], movable: false,
     phrases: [cabinet, cabinets, cupboard, cupboards, dresser, dressers, wardrobe, wardrobes, closet, closets, drawer, drawers]}
  - {name: counter, category: object, size_class: large, size_m: [2.5, 0.65, 0.9], movable: false,
     phrases: [counter, counters, countertop, countertops, counter top, kitchen counter, kitchen counters, worktop, kitchen island]}
  - {name: nightstand, category: object, size_class: mid, size_m: [0.5, 0.4, 0.55], movable: false,
     phrases: [nightstand, nightstands, night stand, night table, bedside table, bedside tables]}
  - {name: microwave, category: object, size_class: small, size_m: [0.5, 0.4, 0.3], movable: false,
     phrases: [microwave, microwaves, microwave oven, microwave ovens]}
  - {name: oven, category: object, size_class: mid, size_m: [0.6, 0.6, 0.9], movable: false,
     phrases: [oven, ovens, stove, stoves, cooker, stovetop]}
  - {name: toaster, category: object, size_class: small, size_m: [0.3, 0.2, 0.2], movable: true,
     phrases: [toaster, toasters]}
  - {name: dishwasher, category: object, size_class: mid, size_m: [0.6, 0.6, 0.85], movable: false,
     phrases: [dishwasher, dishwashers]}
  - {name: washing machine, category: object, size_class: mid, size_m: [0.6, 0.6, 0.85], movable: false,
     phrases: [washing machine, washing machines, washer, dryer]}
  - {name: toilet, category: object, size_class: mid, size_m: [0.4, 0.7, 0.8], movable: false,
     phrases: [toilet, toilets, toilet bowl, commode]}
  - {name: bathtub, category: object, size_class: large, size_m: [1.7, 0.75, 0.6], movable: false,
     phrases: [bathtub, bathtubs, bath tub, tub, tubs, bath]}
  - {name: shower, category: object, size_class: mid, size_m: [0.9, 0.9, 2.0], movable: false,
     phrases: [shower, showers, shower stall]}
  - {name: lamp, category: object, size_class: small, size_m: [0.3, 0.3, 0.5], movable: true,
     phrases: [lamp, lamps, table lamp, floor lamp, desk lamp]}
  - {name: potted plant, category: object, size_class: mid, size_m: [0.4, 0.4, 0.8], movable: true,
     phrases: [potted plant, potted plants, plant, plants, houseplant, houseplants, flower pot]}
  # --- small objects -------------------------------------------------------------------
  - {name: book, category: object, size_class: small, size_m: [0.15, 0.23, 0.03], movable: true,
     phrases: [book, books, magazine, magazines, novel, novels, notebook, notebooks]}
  - {name: bottle, category: object, size_class: small, size_m: [0.08, 0.08, 0.28], movable: true,
     phrases: [bottle, bottles, water bottle, water bottles, wine bottle, wine bottles]}
  - {name: wine glass, category: object, size_class: small, size_m: [0.08, 0.08, 0.2], movable: true,
     phrases: [wine glass, wine glasses, glass, glasses, drinking glass]}
  - {name: plate, category: object, size_class: small, size_m: [0.26, 0.26, 0.03], movable: true,
     phrases: [plate, plates, dish, dishes, platter, platters, saucer, saucers]}
  - {name: bowl, category: object, size_class: small, size_m: [0.18, 0.18, 0.08], movable: true,
     phrases: [bowl, bowls]}
  - {name: fork, category: object, size_class: small, size_m: [0.2, 0.03, 0.02], movable: true,
     phrases: [fork, forks]}
  - {name: knife, category: object, size_class: small, size_m: [0.22, 0.03, 0.02], movable: true,
     phrases: [knife, knives]}
  - {name: spoon, category: object, size_class: small, size_m: [0.18, 0.04, 0.02], movable: true,
     phrases: [spoon, spoons]}
  - {name: keyboard, category: object, size_class: small, size_m: [0.45, 0.15, 0.03], movable: true,
     phrases: [keyboard, keyboards, computer keyboard]}
  - {name: mouse, category: object, size_class: small, size_m: [0.1, 0.06, 0.04], movable: true,
     phrases: [computer mouse, mouse]}
  - {name: remote, category: object, size_class: small, size_m: [0.18, 0.05, 0.02], movable: true,
     phrases: [remote, remotes, remote control, remote controls, controller, controllers]}
  - {name: cell phone, category: object, size_class: small, size_m: [0.15, 0.07, 0.01], movable: true,
     phrases: [cell phone, cell phones, cellphone, cellphones, phone, phones, smartphone, smartphones, mobile phone]}
  - {name: clock, category: object, size_class: small, size_m: [0.3, 0.05, 0.3], movable: true,
     phrases: [clock, clocks, alarm clock]}
  - {name: vase, category: object, size_class: small, size_m: [0.15, 0.15, 0.3], movable: true,
     phrases: [vase, vases]}
  - {name: pillow, category: object, size_class: small, size_m: [0.5, 0.35, 0.15], movable: true,
     phrases: [pillow, pillows, cushion, cushions]}
  - {name: towel, category: object, size_class: small, size_m: [0.5, 0.3, 0.05], movable: true,
     phrases: [towel, towels]}
  - {name: toothbrush, category: object, size_class: small, size_m: [0.19, 0.02, 0.02], movable: true,
     phrases: [toothbrush, toothbrushes]}
  - {name: teddy bear, category: object, size_class: small, size_m: [0.3, 0.25, 0.4], movable: true,
     phrases: [teddy bear, teddy bears, stuffed animal, stuffed animals]}
  - {name: scissors, category: object, size_class: small, size_m: [0.2, 0.08, 0.02], movable: true,
     phrases: [scissors, pair of scissors]}
