<!--
  The tool-use world of Forestier & Oudeyer, IROS 2016, in 3-D: a spatial arm (a base yaw joint
  and 3 pitch joints, segments 0.5, 0.3, 0.2, vertical at rest) with the 2-D scene's two-finger
  gripper, standing on a table; a magnetic stick (left) and a hook-and-loop stick (right) lying
  on the table within reach, each with one reachable and two unreachable objects of its kind,
  two randomly walking animals and 4 static objects, all lying on the table top (z = 0).

  Frame: x to the right, y forward (away from the `perspective` camera), z up; the arm's base is
  at the origin, on the table top. At zero joints the arm points straight up (hand at (0, 0, 1));
  the yaw joint turns the arm's vertical plane about z, and each pitch joint (axis -y in its
  link, so that at yaw 0 the arm is the 2-D arm in the x-z plane, positive angles bending
  towards -x) bends the arm in that plane. Joint targets are in units of pi as in 2-D, so a
  random command can fold the arm towards or below the table top.

  The arm on the table (the 3-D worlds' semantics 2): the arm's links and finger boxes collide with the
  table's top face, the invisible plane `table_top` at z = -0.02 (explicit <pair>s, frictionless
  (condim 1), near-rigid: solref 1 ms, solimp 0.9999, refsafe off so that the time constant is
  not raised to 2 timesteps). Everything else passes through everything, as in the paper (the
  sticks, objects, animals and statics collide with nothing; a held stick passes through the
  table). Where a control step can bring an arm point to the table, the servo targets ramp at
  the `speed_limit` numeric (10 m/s of the fastest arm point, macob/envs/physics.py), so an
  impact dips at most one physics step's motion (2 cm) into the top before the contact pushes
  back; before version 2 the hand went down to 1 m below it. The link1 capsule starts 2 cm
  above its pivot (the base, on the table) so that its end cap does not touch the top at rest.
  The top covers the arm's whole reach: the table spans x in [-1.45, 1.45], y in [-1.1, 1.2].

  Conventions are the 2-D scene's (models/tool_arm_2d.xml), plus:
    - `space_dim` = 3 in <custom>: every item reports (x, y, z), so each object's sensory
      subspace is 9-D (x, y, z at the 3 sample steps) and the hand's 12-D (with the gripper);
    - the text `camera` names the camera videos are rendered from ("perspective", front-top);
      "top" looks straight down like the 2-D scene's camera;
    - sticks move through 3 slides and a ball joint, objects through 3 slides, animals are mocap
      bodies walking in x and y on the table;
    - grasping welds the stick along the last segment: the weld's relpose (the quaternion of a
      -90 degree turn about y) maps the stick's x axis onto link3's z axis, the handle at the
      hand; the backend reads that alignment from the model.
  The table's top face is drawn at z = -0.02 so that the items, centred on their positions at
  z = 0, lie on it (there is no gravity), translucent as before version 2. No shadows: software
  OpenGL renders a frame 3 to 7 times slower with them.

  Layout, chosen by random babbling through the MuJoCo env (DMP variant G, no noise; 30 000
  random commands; the 3-D part of benchmarks/bench_mujoco.py): stick 1 is grasped in 1.27 %
  of the commands, stick 2 in 1.24 %, magnetic 1 moved in 0.18 %, hook-and-loop 1 in 0.19 %
  (the 2-D scene, spec 2.8: 0.6 % per stick, 0.07 to 0.1 % per object); nothing else moves.
  On the table (semantics 2; 4,000 random commands): 2.68 %, 2.20 %, 0.60 % and 0.43 %,
  the hand coming down onto the table and sliding along it to the handles.
    - handles 0.35 from the base, the sticks pointing forward-outward at 60 degrees from the
      x axis (rest ends at (+-0.6, 0.433, 0), 0.74 from the base);
    - reachable objects at (+-1.1, 0, 0): out of the hand's reach (1.0), within the held stick
      end's (1.5); tolerance 0.25;
    - unreachable objects at (+-1.25, +-0.6, 0), 1.39 from the base: tolerance 0, as in the
      original 2-D code (unmovable by the rule, not by distance).
-->
<mujoco model="tool_arm_3d">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 0" integrator="discrete">
    <flag refsafe="disable"/>
  </option>
  <size memory="1M"/>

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
    <numeric name="tolerance_magnetic1" data="0.25"/>
    <numeric name="tolerance_magnetic2" data="0"/>
    <numeric name="tolerance_magnetic3" data="0"/>
    <numeric name="tolerance_hookloop1" data="0.25"/>
    <numeric name="tolerance_hookloop2" data="0"/>
    <numeric name="tolerance_hookloop3" data="0"/>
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
        <geom type="box" size="0.006 0.012 0.03" rgba="0.45 0.06 0.05 1" mass="0.01"/>
      </default>
      <default class="stick">
        <geom type="capsule" size="0.015" mass="0.005"/>
        <default class="stick_slide">
          <joint type="slide" armature="0.001"/>
        </default>
        <default class="stick_ball">
          <joint type="ball" armature="0.001"/>
        </default>
      </default>
      <default class="object">
        <geom type="box" size="0.04 0.04 0.02" mass="0.005"/>
        <joint type="slide" armature="0.001"/>
        <default class="magnetic">
          <geom rgba="0.12 0.35 0.85 1"/>
        </default>
        <default class="hookloop">
          <geom rgba="0.15 0.65 0.2 1"/>
        </default>
      </default>
      <default class="static">
        <geom type="box" size="0.04 0.04 0.02" rgba="0.05 0.05 0.05 1"/>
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
          rgba="0.88 0.9 0.93 0.55" contype="0" conaffinity="0"/>
    <geom name="table_top" type="plane" pos="0 0 -0.02" size="0 0 1" rgba="0 0 0 0"
          contype="0" conaffinity="0" group="5"/>
    <geom name="floor" type="plane" pos="0 0 -0.8" size="8 8 0.1" rgba="0.5 0.52 0.55 1"
          contype="0" conaffinity="0"/>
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

    <body name="stick1" childclass="stick" pos="-0.35 0 0" euler="0 0 2.0943951023931953">
      <joint name="stick1_x" class="stick_slide" axis="1 0 0"/>
      <joint name="stick1_y" class="stick_slide" axis="0 1 0"/>
      <joint name="stick1_z" class="stick_slide" axis="0 0 1"/>
      <joint name="stick1_ball" class="stick_ball"/>
      <geom name="stick1" fromto="0 0 0 0.5 0 0" rgba="0.35 0.5 0.95 1"/>
      <geom name="stick1_tip" type="sphere" size="0.03" pos="0.5 0 0" rgba="0.12 0.35 0.85 1"/>
      <site name="stick1_handle" pos="0 0 0"/>
      <site name="stick1_end" pos="0.5 0 0"/>
    </body>
    <body name="stick2" childclass="stick" pos="0.35 0 0" euler="0 0 1.0471975511965976">
      <joint name="stick2_x" class="stick_slide" axis="1 0 0"/>
      <joint name="stick2_y" class="stick_slide" axis="0 1 0"/>
      <joint name="stick2_z" class="stick_slide" axis="0 0 1"/>
      <joint name="stick2_ball" class="stick_ball"/>
      <geom name="stick2" fromto="0 0 0 0.5 0 0" rgba="0.4 0.8 0.4 1"/>
      <geom name="stick2_tip" type="sphere" size="0.03" pos="0.5 0 0" rgba="0.15 0.65 0.2 1"/>
      <site name="stick2_handle" pos="0 0 0"/>
      <site name="stick2_end" pos="0.5 0 0"/>
    </body>

    <body name="magnetic1" childclass="magnetic" pos="-1.1 0 0">
      <joint name="magnetic1_x" axis="1 0 0"/>
      <joint name="magnetic1_y" axis="0 1 0"/>
      <joint name="magnetic1_z" axis="0 0 1"/>
      <geom name="magnetic1"/>
    </body>
    <body name="magnetic2" childclass="magnetic" pos="-1.25 0.6 0">
      <joint name="magnetic2_x" axis="1 0 0"/>
      <joint name="magnetic2_y" axis="0 1 0"/>
      <joint name="magnetic2_z" axis="0 0 1"/>
      <geom name="magnetic2"/>
    </body>
    <body name="magnetic3" childclass="magnetic" pos="-1.25 -0.6 0">
      <joint name="magnetic3_x" axis="1 0 0"/>
      <joint name="magnetic3_y" axis="0 1 0"/>
      <joint name="magnetic3_z" axis="0 0 1"/>
      <geom name="magnetic3"/>
    </body>
    <body name="hookloop1" childclass="hookloop" pos="1.1 0 0">
      <joint name="hookloop1_x" axis="1 0 0"/>
      <joint name="hookloop1_y" axis="0 1 0"/>
      <joint name="hookloop1_z" axis="0 0 1"/>
      <geom name="hookloop1"/>
    </body>
    <body name="hookloop2" childclass="hookloop" pos="1.25 0.6 0">
      <joint name="hookloop2_x" axis="1 0 0"/>
      <joint name="hookloop2_y" axis="0 1 0"/>
      <joint name="hookloop2_z" axis="0 0 1"/>
      <geom name="hookloop2"/>
    </body>
    <body name="hookloop3" childclass="hookloop" pos="1.25 -0.6 0">
      <joint name="hookloop3_x" axis="1 0 0"/>
      <joint name="hookloop3_y" axis="0 1 0"/>
      <joint name="hookloop3_z" axis="0 0 1"/>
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
    <connect name="attach_magnetic1" body1="stick1" body2="magnetic1" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_magnetic2" body1="stick1" body2="magnetic2" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_magnetic3" body1="stick1" body2="magnetic3" anchor="0.5 0 0"
             active="false"/>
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
