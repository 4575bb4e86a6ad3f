# A catalogue-only world (no Python): make a cup of tea.  Run it with
#   llmgpbt evaluate --world path/to/tea.yaml "f( tea_made? s( fill_kettle switch_on wait_boil pour_tea ) )"
# The schema is documented in docs/worlds.md ("A world without Python").
world: tea
task: Make a cup of tea.
robot: a kitchen robot with one arm, standing at the counter next to a kettle, a tap and a cup
facts:
  - At the start the kettle is empty and switched off.
  - Every skill takes time, and a smaller tree that finishes sooner is better.
initial: {kettle_full: false, kettle_on: false, water_hot: false, tea_made: false}
goal: {tea_made: true}
reference:                 # optional: what a summary compares a result with
  best_fitness: -8.2
  trees: {optimum: "s( fill_kettle switch_on wait_boil pour_tea )"}
  source: the optimum when nothing fails (5 nodes, 57 s)
skills:
  - name: fill_kettle
    kind: action
    description: fill the kettle with water at the tap.
    facts: [The kettle cannot be filled while it is switched on.]
    requires: {kettle_on: false}
    effects: {kettle_full: true}
    seconds: 10
  - name: switch_on
    kind: action
    description: switch the kettle on.
    facts: [The kettle must hold water; the switch sometimes does not catch, then try again.]
    requires: {kettle_full: true}
    effects: {kettle_on: true}
    p_fail: 0.1
    seconds: 2
  - name: wait_boil
    kind: action
    description: wait until the water boils.
    requires: {kettle_on: true}
    effects: {water_hot: true}
    seconds: 40
  - name: pour_tea
    kind: action
    description: pour the hot water into the cup with the tea bag.
    facts: [It needs hot water.]
    requires: {water_hot: true}
    effects: {tea_made: true}
    p_fail: 0.05
    seconds: 5
  - name: wipe_counter
    kind: action
    description: wipe the counter (it does not help making tea).
    seconds: 5
  - name: "kettle_full?"
    kind: condition
    description: the kettle holds water.
  - name: "kettle_on?"
    kind: condition
    description: the kettle is switched on.
  - name: "water_hot?"
    kind: condition
    description: the water in the kettle is boiling hot.
  - name: "tea_made?"
    kind: condition
    description: the cup of tea is ready.
