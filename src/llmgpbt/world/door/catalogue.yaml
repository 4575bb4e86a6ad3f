# Skills of the door world (llmgpbt.world.door): a mobile robot must get into a room
# through a door that may be locked, and close the door behind it.
facts:
  - At the start the robot stands in the corridor, the door is closed, and the robot has no key.
  - The key hangs on a key rack in the corridor, away from the door.
  - Every skill takes time, and a smaller tree that finishes sooner is better.
skills:
  - name: go_to_door
    kind: action
    description: drive to the door (from the corridor side).
    facts: [The robot may slip and fail to arrive; it can try again.]
  - name: fetch_key
    kind: action
    description: drive to the key rack and take the key.
    facts: [Afterwards the robot stands at the key rack, not at the door.]
  - name: unlock_door
    kind: action
    description: unlock the door with the key.
    facts: [It needs the robot at the door holding the key; the key may jam, then try again.]
  - name: open_door
    kind: action
    description: open the door.
    facts: [It needs the robot at the door and the door unlocked; the door may stick, then try again.]
  - name: pass_door
    kind: action
    description: drive through the open door into the room.
    facts: [It needs the robot at the door and the door open.]
  - name: close_door
    kind: action
    description: close the door.
    facts: [It needs the door open and the robot at the door or in the room.]
  - name: go_to_start
    kind: action
    description: drive back to the start position in the corridor.
  - name: ring_bell
    kind: action
    description: ring the door bell (nobody answers).
  - name: wait
    kind: action
    description: wait for one second.
  - name: task_done?
    kind: condition
    description: the robot is in the room and the door is closed.
  - name: in_room?
    kind: condition
    description: the robot is in the room.
  - name: at_door?
    kind: condition
    description: the robot stands at the door.
  - name: door_open?
    kind: condition
    description: the door is open.
  - name: door_locked?
    kind: condition
    description: the door is locked.
  - name: have_key?
    kind: condition
    description: the robot holds the key.
