<!--
  A worked example of a new scene (docs/scenes.md): models/tool_arm_2d.xml with one more object,
  a fourth magnetic object `magnetic4` at (0, 1.35), in reach of the magnetic stick's end. The
  three changes to the copy, each marked "added": its <custom> role and tolerance, its body, and
  its attach equality for the MuJoCo backends. The sensory space grows from 93 to 99 dimensions
  and the modular explorers get a 16th module.
-->
<mujoco model="tool_arm_2d_extra">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 0" integrator="discrete">
    <flag contact="disable"/>
  </option>
  <size memory="1M"/>

  <visual>
    <global offwidth="960" offheight="960"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.2 0.2 0.2" specular="0 0 0"/>
  </visual>

  <custom>
    <numeric name="sample_steps" data="15 32 49"/>
    <numeric name="sensory_bound" data="1.5"/>
    <numeric name="animal_step_std" data="0.01"/>
    <text name="item_hand" data="hand"/>
    <text name="item_stick1" data="stick magnetic"/>
    <text name="item_stick2" data="stick hookloop"/>
    <text name="item_magnetic1" data="object magnetic"/>
    <text name="item_magnetic2" data="object magnetic"/>
    <text name="item_magnetic3" data="object magnetic"/>
    <text name="item_magnetic4" data="object magnetic"/>  <!-- added -->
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
    <numeric name="tolerance_magnetic4" data="0.25"/>  <!-- added -->
    <numeric name="tolerance_hookloop1" data="0.25"/>
    <numeric name="tolerance_hookloop2" data="0"/>
    <numeric name="tolerance_hookloop3" data="0"/>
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
        <geom type="box" size="0.006 0.03 0.01" rgba="0.45 0.06 0.05 1" mass="0.01"/>
      </default>
      <default class="stick">
        <geom type="capsule" size="0.012" mass="0.005"/>
        <default class="stick_slide">
          <joint type="slide" armature="0.001"/>
        </default>
        <default class="stick_yaw">
          <joint type="hinge" axis="0 0 1" armature="0.001"/>
        </default>
      </default>
      <default class="object">
        <geom type="box" size="0.04 0.04 0.01" mass="0.005"/>
        <joint type="slide" armature="0.001"/>
        <default class="magnetic">
          <geom rgba="0.12 0.35 0.85 1"/>
        </default>
        <default class="hookloop">
          <geom rgba="0.15 0.65 0.2 1"/>
        </default>
      </default>
      <default class="static">
        <geom type="box" size="0.04 0.04 0.01" rgba="0.05 0.05 0.05 1"/>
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
    <!-- orthographic, straight down: fovy is the visible height in metres, y in [-1.55, 1.65]
         around the arm's base (its disc at the origin): the hand's reach (radius 1.0), a held
         stick's (1.5, where it takes the objects) and every rest position; x in [-1.6, 1.6] in
         a square frame, [-2.13, 2.13] in a 4:3 one -->
    <camera name="top" pos="0 0.05 4" xyaxes="1 0 0 0 1 0" projection="orthographic" fovy="3.2"/>
    <geom name="base" type="cylinder" size="0.06 0.005" pos="0 0 -0.02" rgba="0.25 0.25 0.3 1"
          contype="0" conaffinity="0"/>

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
    <!-- added -->
    <body name="magnetic4" childclass="magnetic" pos="0 1.35 0">
      <joint name="magnetic4_x" axis="1 0 0"/>
      <joint name="magnetic4_y" axis="0 1 0"/>
      <geom name="magnetic4"/>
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
    <connect name="attach_magnetic1" body1="stick1" body2="magnetic1" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_magnetic2" body1="stick1" body2="magnetic2" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_magnetic3" body1="stick1" body2="magnetic3" anchor="0.5 0 0"
             active="false"/>
    <connect name="attach_magnetic4" body1="stick1" body2="magnetic4" anchor="0.5 0 0"
             active="false"/>  <!-- added -->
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
