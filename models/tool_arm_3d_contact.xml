<!--
  The 3-D tool-use world of models/tool_arm_3d.xml with contact physics under gravity
  (`make_env("mujoco-3d-contact")`): the same arm, gripper, items and `item_*` texts (so the motor
  space, 15, and the sensory layout, 138, are the original's), the sticks and objects lying on a
  real table. Differences in layout: the reachable objects at (+-1.15, 0, 0) instead of
  (+-1.1, 0, 0), out of the finger boxes' reach (1.064 m from the base), and the sticks' tip
  spheres as thin as the sticks (radius 0.015) so that a stick lies flat on the table
  (its axis at z = -0.005).

  What collides with what (contype / conaffinity bits: 1 sticks, 2 objects, 4 hand, 8 table,
  floor and statics): stick <-> stick, stick <-> object, stick <-> table / floor / static,
  object <-> object, object <-> table / floor / static, hand (the finger boxes, frozen on the
  last link by the backend) <-> object. The arm's links and finger boxes collide with the
  table's top face as in models/tool_arm_3d.xml (the plane `table_top`, explicit <pair>s:
  semantics 2); the base and the animals collide with nothing; the hand does not collide
  with the sticks (grasping is the weld rule of models/tool_arm_3d.xml, at the handle's current
  position). A held stick, welded to the near-rigid arm, can still be driven into the table.
  Speed limit (`speed_limit`, 10 m/s, macob/envs/physics.py): near the table, and from the first
  grasp on, the servo targets ramp so that no arm point (nor a held stick's end) moves faster.
  Bodies: objects are free bodies (5 g boxes) resting on the table under gravity (9.81 m/s^2),
  sticks 5 g capsules on 3 slides and a ball joint; both slide with contact friction 0.5 on the
  table top (z = -0.02) and stop; what falls off the table lands on the floor (z = -0.8). Contacts
  solref (0.005 s, 1), MuJoCo's default solimp. The arm's stiff servos hold it against gravity.
  Sleeping (MuJoCo's island sleeping, `<flag sleep="enable"/>`): the sticks and objects start asleep
  (`sleep="init"`), so the bodies resting on the table cost nothing until a contact, a weld or
  the magnet's force wakes them (without it their ~30 table contacts made a tool-using movement
  4-5 times slower); the arm, actuated, never sleeps.
  Magnets and hook-and-loop (macob/envs/contact.py) as in models/tool_arm_2d_contact.xml:
  `magnet_range` 0.15 m and `magnet_force` 0.5 N (10 times an object's weight, so a held
  magnetic stick lifts a magnetic object off the table); a hook-and-loop object that touches
  `stick2_tip` is connected there until the reset. The object tolerances are 0: no rule catches
  an object.
-->
<mujoco model="tool_arm_3d_contact">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="discrete">
    <flag refsafe="disable" sleep="enable"/>
  </option>
  <size memory="4M"/>

  <visual>
    <global offwidth="960" offheight="960"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.35 0.35 0.35" specular="0 0 0"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.98 0.98 0.98"
             rgb2="0.82 0.86 0.9" width="64" height="64"/>
  </asset>

  <custom>
    <numeric name="space_dim" data="3"/>
    <numeric name="sample_steps" data="15 32 49"/>
    <numeric name="sensory_bound" data="1.5"/>
    <numeric name="animal_step_std" data="0.01"/>
    <numeric name="speed_limit" data="10"/>
    <text name="camera" data="perspective"/>
    <text name="item_hand" data="hand"/>
    <text name="item_stick1" data="stick magnetic"/>
    <text name="item_stick2" data="stick hookloop"/>
    <text name="item_magnetic1" data="object magnetic"/>
    <text name="item_magnetic2" data="object magnetic"/>
    <text name="item_magnetic3" data="object magnetic"/>
    <text name="item_hookloop1" data="object hookloop"/>
    <text name="item_hookloop2" data="object hookloop"/>
    <text name="item_hookloop3" data="object hookloop"/>
    <text name="item_cat" data="animal"/>
    <text name="item_dog" data="animal"/>
    <text name="item_static1" data="static"/>
    <text name="item_static2" data="static"/>
    <text name="item_static3" data="static"/>
    <text name="item_static4" data="static"/>
    <numeric name="tolerance_stick1" data="0.25"/>
    <numeric name="tolerance_stick2" data="0.25"/>
    <numeric name="tolerance_magnetic1" data="0"/>
    <numeric name="tolerance_magnetic2" data="0"/>
    <numeric name="tolerance_magnetic3" data="0"/>
    <numeric name="tolerance_hookloop1" data="0"/>
    <numeric name="tolerance_hookloop2" data="0"/>
    <numeric name="tolerance_hookloop3" data="0"/>
    <numeric name="magnet_range" data="0.15"/>
    <numeric name="magnet_force" data="0.5"/>
  </custom>

  <default>
    <equality solref="0.00005 1" solimp="0.99 0.999 0.001 0.5 2"/>
    <pair condim="1" solref="0.001 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
    <default class="tool_arm">
      <geom contype="0" conaffinity="0" group="0"/>
      <site group="3" size="0.01"/>
      <default class="link">
        <joint type="hinge" axis="0 -1 0" range="-3.141592653589793 3.141592653589793"
               armature="1" damping="0"/>
        <geom type="capsule" size="0.02" rgba="0.8 0.12 0.1 1" mass="0.1"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="1 0 0" range="0 0.03" armature="0.1"/>
        <geom type="box" size="0.006 0.012 0.03" rgba="0.45 0.06 0.05 1" mass="0.01"
              contype="4" conaffinity="0"/>
      </default>
      <default class="stick">
        <geom type="capsule" size="0.015" mass="0.005" contype="1" conaffinity="9"
              friction="0.5" solref="0.005 1"/>
        <default class="stick_slide">
          <joint type="slide" armature="0.001"/>
        </default>
        <default class="stick_ball">
          <joint type="ball" armature="0.001"/>
        </default>
      </default>
      <default class="object">
        <geom type="box" size="0.04 0.04 0.02" mass="0.005" contype="2" conaffinity="15"
              friction="0.5" solref="0.005 1"/>
        <default class="magnetic">
          <geom rgba="0.12 0.35 0.85 1"/>
        </default>
        <default class="hookloop">
          <geom rgba="0.15 0.65 0.2 1"/>
        </default>
      </default>
      <default class="static">
        <geom type="box" size="0.04 0.04 0.02" rgba="0.05 0.05 0.05 1" contype="8"
              conaffinity="0" friction="0.5" solref="0.005 1"/>
      </default>
      <default class="animal">
        <geom type="ellipsoid" size="0.06 0.04 0.02"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="top_light" pos="0 0 4" dir="0.3 0.4 -1" directional="true"
           diffuse="0.55 0.55 0.55" castshadow="false"/>
    <geom name="table" type="box" pos="0 0.05 -0.045" size="1.45 1.15 0.025"
          rgba="0.88 0.9 0.93 0.55" contype="8" conaffinity="0" friction="0.5"
          solref="0.005 1"/>
    <geom name="table_top" type="plane" pos="0 0 -0.02" size="0 0 1" rgba="0 0 0 0"
          contype="0" conaffinity="0" group="5"/>
    <geom name="floor" type="plane" pos="0 0 -0.8" size="8 8 0.1" rgba="0.5 0.52 0.55 1"
          contype="8" conaffinity="0" friction="0.5" solref="0.005 1"/>
    <geom name="base" type="cylinder" pos="0 0 -0.01" size="0.07 0.01" rgba="0.3 0.3 0.33 1"
          contype="0" conaffinity="0"/>
    <!-- perspective, from the front-top (in front of the arm, a little to the right, looking
         forward and down at the base): the whole table, the arm and a held stick's reach fill
         a square frame, with no sky -->
    <camera name="perspective" pos="0.2 -2.3 3.0" fovy="47"
            xyaxes="0.996241 0.08663 0 -0.068654 0.789519 0.609875"/>
    <!-- orthographic, straight down: fovy is the visible height in metres -->
    <camera name="top" pos="0 0.1 4" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="3.3"/>

    <body name="link1" childclass="link" pos="0 0 0">
      <joint name="yaw" axis="0 0 1"/>
      <joint name="pitch1"/>
      <geom name="link1" fromto="0 0 0.02 0 0 0.5"/>
      <body name="link2" pos="0 0 0.5">
        <joint name="pitch2"/>
        <geom name="link2" fromto="0 0 0 0 0 0.3"/>
        <body name="link3" pos="0 0 0.3">
          <joint name="pitch3"/>
          <geom name="link3" fromto="0 0 0 0 0 0.2"/>
          <site name="hand" pos="0 0 0.2"/>
          <body name="finger_left" childclass="finger" pos="-0.012 0 0.2">
            <joint name="finger_left" axis="-1 0 0"/>
            <geom name="finger_left" pos="0 0 0.03"/>
          </body>
          <body name="finger_right" childclass="finger" pos="0.012 0 0.2">
            <joint name="finger_right" axis="1 0 0"/>
            <geom name="finger_right" pos="0 0 0.03"/>
          </body>
        </body>
      </body>
    </body>

    <body name="stick1" childclass="stick" sleep="init" pos="-0.35 0 -0.005" euler="0 0 2.0943951023931953">
      <joint name="stick1_x" class="stick_slide" axis="1 0 0"/>
      <joint name="stick1_y" class="stick_slide" axis="0 1 0"/>
      <joint name="stick1_z" class="stick_slide" axis="0 0 1"/>
      <joint name="stick1_ball" class="stick_ball"/>
      <geom name="stick1" fromto="0 0 0 0.5 0 0" rgba="0.35 0.5 0.95 1"/>
      <geom name="stick1_tip" type="sphere" size="0.015" pos="0.5 0 0" rgba="0.12 0.35 0.85 1"/>
      <site name="stick1_handle" pos="0 0 0"/>
      <site name="stick1_end" pos="0.5 0 0"/>
    </body>
    <body name="stick2" childclass="stick" sleep="init" pos="0.35 0 -0.005" euler="0 0 1.0471975511965976">
      <joint name="stick2_x" class="stick_slide" axis="1 0 0"/>
      <joint name="stick2_y" class="stick_slide" axis="0 1 0"/>
      <joint name="stick2_z" class="stick_slide" axis="0 0 1"/>
      <joint name="stick2_ball" class="stick_ball"/>
      <geom name="stick2" fromto="0 0 0 0.5 0 0" rgba="0.4 0.8 0.4 1"/>
      <geom name="stick2_tip" type="sphere" size="0.015" pos="0.5 0 0" rgba="0.15 0.65 0.2 1"/>
      <site name="stick2_handle" pos="0 0 0"/>
      <site name="stick2_end" pos="0.5 0 0"/>
    </body>

    <body name="magnetic1" childclass="magnetic" sleep="init" pos="-1.15 0 0">
      <freejoint name="magnetic1_free"/>
      <geom name="magnetic1"/>
    </body>
    <body name="magnetic2" childclass="magnetic" sleep="init" pos="-1.25 0.6 0">
      <freejoint name="magnetic2_free"/>
      <geom name="magnetic2"/>
    </body>
    <body name="magnetic3" childclass="magnetic" sleep="init" pos="-1.25 -0.6 0">
      <freejoint name="magnetic3_free"/>
      <geom name="magnetic3"/>
    </body>
    <body name="hookloop1" childclass="hookloop" sleep="init" pos="1.15 0 0">
      <freejoint name="hookloop1_free"/>
      <geom name="hookloop1"/>
    </body>
    <body name="hookloop2" childclass="hookloop" sleep="init" pos="1.25 0.6 0">
      <freejoint name="hookloop2_free"/>
      <geom name="hookloop2"/>
    </body>
    <body name="hookloop3" childclass="hookloop" sleep="init" pos="1.25 -0.6 0">
      <freejoint name="hookloop3_free"/>
      <geom name="hookloop3"/>
    </body>

    <body name="cat" childclass="animal" pos="-0.25 0.95 0" mocap="true">
      <geom name="cat" rgba="0.95 0.55 0.1 1"/>
    </body>
    <body name="dog" childclass="animal" pos="0.25 0.95 0" mocap="true">
      <geom name="dog" rgba="0.6 0.3 0.1 1"/>
    </body>

    <body name="static1" childclass="static" pos="-0.7 0.8 0">
      <geom name="static1"/>
    </body>
    <body name="static2" childclass="static" pos="-0.7 -0.8 0">
      <geom name="static2"/>
    </body>
    <body name="static3" childclass="static" pos="0.7 0.8 0">
      <geom name="static3"/>
    </body>
    <body name="static4" childclass="static" pos="0.7 -0.8 0">
      <geom name="static4"/>
    </body>
  </worldbody>

  <!-- Grasp: the stick's handle (its body origin) at the hand site (0 0 0.2 in link3), the
       stick's x axis along link3's z axis (a -90 degree turn about y); the backend rewrites the
       quaternion when the stick-angle noise is on. Attach: the object's origin at the stick
       end. -->
  <!-- The arm on the table: its links and finger boxes against the table's top face -->
  <contact>
    <pair geom1="link1" geom2="table_top"/>
    <pair geom1="link2" geom2="table_top"/>
    <pair geom1="link3" geom2="table_top"/>
    <pair geom1="finger_left" geom2="table_top"/>
    <pair geom1="finger_right" geom2="table_top"/>
  </contact>

  <equality>
    <weld name="grasp_stick1" body1="link3" body2="stick1" anchor="0 0 0"
          relpose="0 0 0.2 0.7071067811865476 0 -0.7071067811865476 0" active="false"/>
    <weld name="grasp_stick2" body1="link3" body2="stick2" anchor="0 0 0"
          relpose="0 0 0.2 0.7071067811865476 0 -0.7071067811865476 0" active="false"/>
    <connect name="attach_hookloop1" body1="stick2" body2="hookloop1" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_hookloop2" body1="stick2" body2="hookloop2" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_hookloop3" body1="stick2" body2="hookloop3" anchor="0.5 0 0"
             active="false"/>
  </equality>

  <actuator>
    <position name="yaw" joint="yaw" kp="100000000" kv="20000"/>
    <position name="pitch1" joint="pitch1" kp="100000000" kv="20000"/>
    <position name="pitch2" joint="pitch2" kp="100000000" kv="20000"/>
    <position name="pitch3" joint="pitch3" kp="100000000" kv="20000"/>
    <position name="finger_left" joint="finger_left" kp="250" kv="5" ctrlrange="0 0.03"/>
    <position name="finger_right" joint="finger_right" kp="250" kv="5" ctrlrange="0 0.03"/>
  </actuator>
</mujoco>
