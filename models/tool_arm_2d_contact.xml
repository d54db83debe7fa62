<!--
  The 2-D tool-use world of models/tool_arm_2d.xml with contact physics (`make_env("mujoco-contact")`):
  the same arm, gripper, sticks, objects, animals and statics at the same places, with the same
  `item_*` texts (roles, kinds, order), so the motor space and the sensory layout are the
  original's. What differs is how the tools act: through contacts and forces, not rules.

  What collides with what (contype / conaffinity bits: 1 sticks, 2 objects, 4 hand, 8 statics):
    - stick <-> stick, stick <-> object, stick <-> static, object <-> object, object <-> static,
      hand (the two finger boxes, frozen on the last link by the backend) <-> object;
    - the arm's links, the animals and the floor collide with nothing; the hand does not collide
      with the sticks (grasping is the weld rule, below). Objects at rest lie beyond the hand's
      reach (the nearest box corner is 1.09 m from the base, the finger boxes reach 1.064 m), so
      only a tool can bring an object within the hand's reach.
  Motion on the table (the z = 0 plane, no gravity): the table's friction is viscous, the damping
  of the sticks' and objects' slide joints, 0.25 N s / m: a 5 g body's speed decays with time
  constant 0.02 s (a body hit at 1 m/s stops within 2 cm, one hit at 50 m/s within 1 m); the
  sticks' yaw hinges 0.01 N m s / rad. No dry friction (`frictionloss`): its constraint rows,
  one per dof at every step, made a movement 40 % slower. Contacts between items:
  friction 0.3 (condim 3), solref (0.005 s, 1) (stiff enough that a magnet-held object sinks
  ~1 mm into the tip), MuJoCo's default solimp.
  Grasping: as in models/tool_arm_2d.xml, a weld of link3 and the stick when the gripper closes
  within tolerance of the stick's handle (wherever the handle is now: a pushed stick is grasped
  at its new place).
  Magnets and hook-and-loop, read by macob/envs/contact.py:
    - `magnet_range` (m) and `magnet_force` (N): a magnetic object whose origin is within
      magnet_range of the magnetic stick's end is pulled towards the end with
      magnet_force * (1 - distance / magnet_range) (applied at its origin, the opposite force on
      the stick at its end);
    - a hook-and-loop object that touches the hook-and-loop stick's end (the `stick2_tip` geom)
      sticks there: its `attach_<name>` connect is switched on at the contact point and holds
      until the reset;
    - a magnetic object is never held by the hook-and-loop end, a hook-and-loop object never
      pulled by the magnet: each is only pushed by the other stick.
  The object tolerances are 0: no rule catches an object (the physics moves it).
  Speed limit (`speed_limit`, 10 m/s; the world's semantics 2, macob/envs/servo.py): from the first
  grasp of a movement on, each control step's servo targets ramp over as many physics steps as
  keep every point of the arm and of a held stick under 10 m/s (before it the arm can touch
  nothing, so it moves as in models/tool_arm_2d.xml). Without it the stiff servo covered a DMP
  jump of up to pi within one 2 ms physics step, and a held stick flung what it hit out of the
  box (16.8 % of the tool-using commands that moved an object; docs/results/contact.md).
-->
<mujoco model="tool_arm_2d_contact">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 0" integrator="discrete"/>
  <size memory="4M"/>

  <visual>
    <global offwidth="960" offheight="960"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.2 0.2 0.2" specular="0 0 0"/>
  </visual>

  <custom>
    <numeric name="sample_steps" data="15 32 49"/>
    <numeric name="sensory_bound" data="1.5"/>
    <numeric name="animal_step_std" data="0.01"/>
    <numeric name="speed_limit" data="10"/>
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
    <default class="tool_arm">
      <geom contype="0" conaffinity="0" group="0"/>
      <site group="3" size="0.01"/>
      <default class="link">
        <joint type="hinge" axis="0 0 1" range="-3.141592653589793 3.141592653589793"
               armature="1" damping="0"/>
        <geom type="capsule" size="0.02" rgba="0.8 0.12 0.1 1" mass="0.1"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="1 0 0" range="0 0.03" armature="0.1"/>
        <geom type="box" size="0.006 0.03 0.01" rgba="0.45 0.06 0.05 1" mass="0.01"
              contype="4" conaffinity="0"/>
      </default>
      <default class="stick">
        <geom type="capsule" size="0.012" mass="0.005" contype="1" conaffinity="9"
              friction="0.3" solref="0.005 1"/>
        <default class="stick_slide">
          <joint type="slide" armature="0.001" damping="0.25"/>
        </default>
        <default class="stick_yaw">
          <joint type="hinge" axis="0 0 1" armature="0.001" damping="0.01"/>
        </default>
      </default>
      <default class="object">
        <geom type="box" size="0.04 0.04 0.01" mass="0.005" contype="2" conaffinity="15"
              friction="0.3" solref="0.005 1"/>
        <joint type="slide" armature="0.001" damping="0.25"/>
        <default class="magnetic">
          <geom rgba="0.12 0.35 0.85 1"/>
        </default>
        <default class="hookloop">
          <geom rgba="0.15 0.65 0.2 1"/>
        </default>
      </default>
      <default class="static">
        <geom type="box" size="0.04 0.04 0.01" rgba="0.05 0.05 0.05 1" contype="8"
              conaffinity="0" friction="0.3" solref="0.005 1"/>
      </default>
      <default class="animal">
        <geom type="ellipsoid" size="0.05 0.035 0.01"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="top_light" pos="0 0.5 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" pos="0 0.5 -0.05" size="2.2 2.2 0.1" rgba="0.96 0.96 0.93 1"
          contype="0" conaffinity="0"/>
    <!-- orthographic, straight down: fovy is the visible height in metres, y in [-1.05, 1.75]
         (the base at the bottom, as in the paper's Fig. 1): the whole arm in any pose (it
         reaches 1.064 m), every rest position and where a held stick takes the objects; x in
         [-1.4, 1.4] in a square frame, [-1.87, 1.87] in a 4:3 one -->
    <camera name="top" pos="0 0.35 4" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="2.8"/>

    <body name="link1" childclass="link" pos="0 0 0">
      <joint name="joint1"/>
      <geom name="link1" fromto="0 0 0 0 0.5 0"/>
      <body name="link2" pos="0 0.5 0">
        <joint name="joint2"/>
        <geom name="link2" fromto="0 0 0 0 0.3 0"/>
        <body name="link3" pos="0 0.3 0">
          <joint name="joint3"/>
          <geom name="link3" fromto="0 0 0 0 0.2 0"/>
          <site name="hand" pos="0 0.2 0"/>
          <body name="finger_left" childclass="finger" pos="-0.012 0.2 0">
            <joint name="finger_left" axis="-1 0 0"/>
            <geom name="finger_left" pos="0 0.03 0"/>
          </body>
          <body name="finger_right" childclass="finger" pos="0.012 0.2 0">
            <joint name="finger_right" axis="1 0 0"/>
            <geom name="finger_right" pos="0 0.03 0"/>
          </body>
        </body>
      </body>
    </body>

    <body name="stick1" childclass="stick" pos="-0.75 0.25 0" euler="0 0 2.356194490192345">
      <joint name="stick1_x" class="stick_slide" axis="1 0 0"/>
      <joint name="stick1_y" class="stick_slide" axis="0 1 0"/>
      <joint name="stick1_yaw" class="stick_yaw"/>
      <geom name="stick1" fromto="0 0 0 0.5 0 0" rgba="0.35 0.5 0.95 1"/>
      <geom name="stick1_tip" type="sphere" size="0.025" pos="0.5 0 0" rgba="0.12 0.35 0.85 1"/>
      <site name="stick1_handle" pos="0 0 0"/>
      <site name="stick1_end" pos="0.5 0 0"/>
    </body>
    <body name="stick2" childclass="stick" pos="0.75 0.25 0" euler="0 0 0.7853981633974483">
      <joint name="stick2_x" class="stick_slide" axis="1 0 0"/>
      <joint name="stick2_y" class="stick_slide" axis="0 1 0"/>
      <joint name="stick2_yaw" class="stick_yaw"/>
      <geom name="stick2" fromto="0 0 0 0.5 0 0" rgba="0.4 0.8 0.4 1"/>
      <geom name="stick2_tip" type="sphere" size="0.025" pos="0.5 0 0" rgba="0.15 0.65 0.2 1"/>
      <site name="stick2_handle" pos="0 0 0"/>
      <site name="stick2_end" pos="0.5 0 0"/>
    </body>

    <body name="magnetic1" childclass="magnetic" pos="-0.3 1.1 0">
      <joint name="magnetic1_x" axis="1 0 0"/>
      <joint name="magnetic1_y" axis="0 1 0"/>
      <geom name="magnetic1"/>
    </body>
    <body name="magnetic2" childclass="magnetic" pos="-0.5 1.5 0">
      <joint name="magnetic2_x" axis="1 0 0"/>
      <joint name="magnetic2_y" axis="0 1 0"/>
      <geom name="magnetic2"/>
    </body>
    <body name="magnetic3" childclass="magnetic" pos="-0.3 1.5 0">
      <joint name="magnetic3_x" axis="1 0 0"/>
      <joint name="magnetic3_y" axis="0 1 0"/>
      <geom name="magnetic3"/>
    </body>
    <body name="hookloop1" childclass="hookloop" pos="0.3 1.1 0">
      <joint name="hookloop1_x" axis="1 0 0"/>
      <joint name="hookloop1_y" axis="0 1 0"/>
      <geom name="hookloop1"/>
    </body>
    <body name="hookloop2" childclass="hookloop" pos="0.3 1.5 0">
      <joint name="hookloop2_x" axis="1 0 0"/>
      <joint name="hookloop2_y" axis="0 1 0"/>
      <geom name="hookloop2"/>
    </body>
    <body name="hookloop3" childclass="hookloop" pos="0.5 1.5 0">
      <joint name="hookloop3_x" axis="1 0 0"/>
      <joint name="hookloop3_y" axis="0 1 0"/>
      <geom name="hookloop3"/>
    </body>

    <body name="cat" childclass="animal" pos="-0.1 1.1 0" mocap="true">
      <geom name="cat" rgba="0.95 0.55 0.1 1"/>
    </body>
    <body name="dog" childclass="animal" pos="0.1 1.1 0" mocap="true">
      <geom name="dog" rgba="0.6 0.3 0.1 1"/>
    </body>

    <body name="static1" childclass="static" pos="-0.7 1.1 0">
      <geom name="static1"/>
    </body>
    <body name="static2" childclass="static" pos="-0.5 1.1 0">
      <geom name="static2"/>
    </body>
    <body name="static3" childclass="static" pos="0.5 1.1 0">
      <geom name="static3"/>
    </body>
    <body name="static4" childclass="static" pos="0.7 1.1 0">
      <geom name="static4"/>
    </body>
  </worldbody>

  <!-- Grasp: the stick's handle (its body origin) at the hand site (0 0.2 0 in link3), the stick
       along the last segment (+90 degrees about z from link3's frame); the backend rewrites the
       quaternion when the stick-angle noise is on. Attach: the object's origin at the stick end. -->
  <equality>
    <weld name="grasp_stick1" body1="link3" body2="stick1" anchor="0 0 0"
          relpose="0 0.2 0 0.7071067811865476 0 0 0.7071067811865476" active="false"/>
    <weld name="grasp_stick2" body1="link3" body2="stick2" anchor="0 0 0"
          relpose="0 0.2 0 0.7071067811865476 0 0 0.7071067811865476" active="false"/>
    <connect name="attach_hookloop1" body1="stick2" body2="hookloop1" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_hookloop2" body1="stick2" body2="hookloop2" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_hookloop3" body1="stick2" body2="hookloop3" anchor="0.5 0 0"
             active="false"/>
  </equality>

  <actuator>
    <position name="joint1" joint="joint1" kp="100000000" kv="20000"/>
    <position name="joint2" joint="joint2" kp="100000000" kv="20000"/>
    <position name="joint3" joint="joint3" kp="100000000" kv="20000"/>
    <position name="finger_left" joint="finger_left" kp="250" kv="5" ctrlrange="0 0.03"/>
    <position name="finger_right" joint="finger_right" kp="250" kv="5" ctrlrange="0 0.03"/>
  </actuator>
</mujoco>
