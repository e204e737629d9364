<mujoco model="base">
  <compiler angle="radian" inertiagrouprange="0 0" autolimits="true" />
  <option impratio="20" cone="elliptic" timestep="0.002" iterations="50" ls_iterations="50" />
  <size nconmax="5000" njmax="5000" />
  <asset>
  </asset>
  <visual>
    <map znear="0.001" />
  </visual>
  <actuator>
    <motor ctrllimited="true" ctrlrange="-176.0 176.0" joint="robot0_joint_1" name="robot0_torq_j1" />
    <motor ctrllimited="true" ctrlrange="-176.0 176.0" joint="robot0_joint_2" name="robot0_torq_j2" />
    <motor ctrllimited="true" ctrlrange="-110.0 110.0" joint="robot0_joint_3" name="robot0_torq_j3" />
    <motor ctrllimited="true" ctrlrange="-110.0 110.0" joint="robot0_joint_4" name="robot0_torq_j4" />
    <motor ctrllimited="true" ctrlrange="-110.0 110.0" joint="robot0_joint_5" name="robot0_torq_j5" />
    <motor ctrllimited="true" ctrlrange="-40.0 40.0" joint="robot0_joint_6" name="robot0_torq_j6" />
    <motor ctrllimited="true" ctrlrange="-40.0 40.0" joint="robot0_joint_7" name="robot0_torq_j7" />
  </actuator>
  <worldbody>
    <body name="table" pos="0.15 0.0 0.875">
      <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="20.000000000000004" diaginertia="1.0708333333333335 0.4208333333333334 1.4833333333333336" />
      <geom pos="0 0 0" size="0.25 0.4 0.025" type="box" group="0" name="table_collision" friction="0.03 0.005 0.0001" rgba="0.5 0.5 0 1" contype="1" conaffinity="0" />
      <site pos="0.0 0.0 0.025" name="table_top" size="0.001 0.001 0.001" rgba="0 0 0 0" />
    </body>
    <light pos="1.0 1.0 1.5" dir="-0.2 -0.2 -1" specular="0.3 0.3 0.3" directional="true" castshadow="false" />
    <camera mode="fixed" name="frontview" pos="1.6 0.0 1.45" quat="0.56 0.43 0.43 0.56" />
    <camera mode="fixed" name="birdview" pos="-0.2 0.0 3.0" quat="0.7071 0 0 0.7071" />
    <camera mode="fixed" name="agentview" pos="0.5 0.0 1.35" quat="0.653 0.271 0.271 0.653" />
    <camera mode="fixed" name="sideview" pos="-0.05651774593317116 1.2761224129427358 1.4879572214102434" quat="0.009905065491771751 0.006877963156909582 0.5912228352893879 0.806418094001364" />
    <body mocap="true" pos="0.0 0.0 -1.0" name="left_eef_target">
      <inertial pos="0.0 0.0 -1.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
    </body>
    <body mocap="true" pos="0.0 0.0 -1.0" name="right_eef_target">
      <inertial pos="0.0 0.0 -1.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
    </body>
    <body name="robot0_base" pos="-0.41000000000000003 0.0 0.912">
      <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
      <camera mode="fixed" name="robot0_robotview" pos="1.0 0 0.4" quat="0.653 0.271 0.271 0.653" />
      <body name="robot0_fixed_base_link" pos="0 0 0">
        <inertial pos="-0.012511184081631972 1.1829859674420922e-05 0.06919517091205254" quat="0.44127480814275394 0.5524046866374598 0.5542896997960938 0.439190772420715" mass="4.017144528611141" diaginertia="0.0184754609893337 0.017813443175651058 0.014825370137991524" />
        <body name="robot0_link_1" pos="0 0 0.15">
          <inertial pos="0.0 -0.03 0.12" quat="0.42890426942016163 0.5621753531356186 -0.5621753531356186 0.42890426942016163" mass="3.4525" diaginertia="0.0218946 0.02183 0.00663837" />
          <geom name="robot0_link_1_collider" type="capsule" group="0" fromto="2.4e-05 -0.015189 0.084622 -4e-06 -0.038659 0.153662" size="0.107849" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
          <site name="robot0_right_center" pos="0 0 0" size="0.01" rgba="1 0.3 0.3 1" group="2" />
          <joint name="robot0_joint_1" pos="0 0 0" axis="0 0 1" limited="true" range="-2.96706 2.96706" damping="0.1" frictionloss="0.1" armature="5.0" />
          <body name="robot0_link_2" pos="0 0 0.19" quat="0 0 0.707107 0.707107">
            <inertial pos="0.0003 0.059 0.042" quat="0.701370911998464 0.08988238872238907 0.08988238872238907 0.701370911998464" mass="3.4821" diaginertia="0.02179 0.0217049 0.00684512" />
            <geom name="robot0_link_2_collider" type="box" group="0" pos="0.000116 0.059604 0.027759" quat="0.017915742 0.709191859 0.704329283 -0.02542036" size="0.123972 0.063429 0.070545" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
            <joint name="robot0_joint_2" pos="0 0 0" axis="0 0 1" limited="true" range="-2.0944 2.0944" damping="0.1" frictionloss="0.1" armature="2.5" />
            <body name="robot0_link_3" pos="0 0.21 0" quat="0 0 0.707107 0.707107">
              <inertial pos="0.0 0.03 0.13" quat="0.5629197502162375 0.4279268101165066 -0.4279268101165066 0.5629197502162375" mass="4.05623" diaginertia="0.0321488 0.03204 0.00799117" />
              <geom name="robot0_link_3_collider" type="capsule" group="0" fromto="-0.000204 0.006435 0.04664 -0.00037 0.043443 0.158504" size="0.097289" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
              <joint name="robot0_joint_3" pos="0 0 0" axis="0 0 1" limited="true" range="-2.96706 2.96706" damping="0.1" frictionloss="0.1" armature="1.6666666666666667" />
              <body name="robot0_link_4" pos="0 0 0.19" quat="0.707107 0.707107 0 0">
                <inertial pos="0.0 0.067 0.034" quat="0.9918868352748872 -0.12712397888820476 0.0 0.0" mass="3.4822" diaginertia="0.02178 0.0216947 0.00684029" />
                <geom name="robot0_link_4_collider" type="box" group="0" pos="0.000142 0.059558 0.027873" quat="0.015948105 0.70911813 0.704459673 -0.025173496" size="0.12392 0.063423 0.070606" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                <joint name="robot0_joint_4" pos="0 0 0" axis="0 0 1" limited="true" range="-2.0944 2.0944" damping="0.1" frictionloss="0.1" armature="1.25" />
                <body name="robot0_link_5" pos="0 0.21 0" quat="0 0 0.707107 0.707107">
                  <inertial pos="0.0001 0.021 0.076" quat="0.3653521024619154 0.6054071697846484 -0.6054071697846484 0.3653521024619154" mass="2.1633" diaginertia="0.0131987 0.01287 0.0036293" />
                  <geom name="robot0_link_5_collider" type="capsule" group="0" fromto="0.000112 0.010908 0.029408 -0.000558 0.069309 0.148844" size="0.089788" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                  <joint name="robot0_joint_5" pos="0 0 0" axis="0 0 1" limited="true" range="-2.96706 2.96706" damping="0.1" frictionloss="0.1" armature="1.0" />
                  <body name="robot0_link_6" pos="0 0.0607 0.19" quat="0.707107 0.707107 0 0">
                    <inertial pos="0.0 0.0006 0.0004" quat="0.9961119014083354 0.08809699128046858 0.0 0.0" mass="2.3466" diaginertia="0.006509 0.00631585 0.00447015" />
                    <geom name="robot0_link_6_collider" type="sphere" group="0" pos="0.000115 0.011682 0.060758" size="0.092641" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                    <joint name="robot0_joint_6" pos="0 0 0" axis="0 0 1" limited="true" range="-2.0944 2.0944" damping="0.1" frictionloss="0.1" armature="0.8333333333333334" />
                    <body name="robot0_link_7" pos="0 0.081 0.0607" quat="0 0 0.707107 0.707107">
                      <inertial pos="0.0 0.0 0.02" quat="0.9230682837881569 0.0 0.0 0.38463611825254634" mass="3.129" diaginertia="0.0152362 0.0140538 0.002872" />
                      <geom name="robot0_link_7_collider" type="box" group="0" pos="-1.2e-05 5.8e-05 0.022081" quat="0.999997249 -0.000474279 -0.000911889 0.002108455" size="0.047296 0.045013 0.022382" contype="0" conaffinity="1" rgba="0.6 0.6 0.65 1" />
                      <joint name="robot0_joint_7" pos="0 0 0" axis="0 0 1" limited="true" range="-3.05433 3.05433" damping="0.1" frictionloss="0.1" armature="0.7142857142857143" />
                      <body name="robot0_right_hand" pos="0 0 0.044" quat="0 0 0 1">
                        <inertial pos="0.0 0.0 0.044" quat="0.0 0.0 0.0 1.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                        <camera mode="fixed" name="robot0_eye_in_hand" pos="0.05 0 0" quat="0 0.707108 0.707108 0" fovy="75" />
                        <body name="gripper0_right_wiping_gripper" pos="0 0 0.015" quat="0.707107 0 0 -0.707107">
                          <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.03" diaginertia="0.01 0.01 0.01" />
                          <site name="gripper0_right_ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 1" type="sphere" group="1" />
                          <geom type="box" group="0" pos="0.055 0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface1a" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="box" group="0" pos="-0.055 0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface1g" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="sphere" group="0" pos="0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner1" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner1_site" />
                          <geom type="sphere" group="0" pos="-0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner2" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="-0.06 0.025 0.015" size="0.001" name="gripper0_right_wiping_corner2_site" />
                          <geom type="box" group="0" pos="0.055 -0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface2a" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="box" group="0" pos="-0.055 -0.02 0.0" size="0.005 0.01 0.015" name="gripper0_right_wiping_surface2g" solimp="0.2 0.9 0.01" solmix="10000" solref="0.05 1" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <geom type="sphere" group="0" pos="0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner3" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner3_site" />
                          <geom type="sphere" group="0" pos="-0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner4" solimp="0.0 0.1 0.01" solmix="10000" solref="1 2" rgba="0 0 0.5 1" friction="0.001 0.005 0.0001" contype="0" conaffinity="1" />
                          <site type="sphere" pos="-0.06 -0.025 0.015" size="0.001" name="gripper0_right_wiping_corner4_site" />
                          <body name="gripper0_right_eef" pos="0 0 0.015" quat="1 0 0 0">
                            <inertial pos="0.0 0.0 0.015" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
                            <site name="gripper0_right_grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0.5" type="sphere" group="1" />
                            <site name="gripper0_right_ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105  0 0.707108 0 " rgba="1 0 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1" />
                            <site name="gripper0_right_ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1" />
                            <site name="gripper0_right_grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0.3" type="cylinder" group="1" />
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="fixed_mount0_base" pos="0.0 0.0 0.01">
        <inertial pos="0.0 0.0 0.01" quat="1.0 0.0 0.0 0.0" mass="0.0" diaginertia="0.0 0.0 0.0" />
        <body name="fixed_mount0_controller_box" pos="0 0 0">
          <inertial pos="-0.325 0.0 -0.38" quat="1.0 0.0 0.0 0.0" mass="46.64" diaginertia="1.71363 1.27988 0.809981" />
        </body>
        <body name="fixed_mount0_pedestal_feet" pos="0 0 0">
          <inertial pos="-0.1225 0.0 -0.758" quat="1.0 0.0 0.0 0.0" mass="167.09" diaginertia="8.16095 9.59375 15.0785" />
        </body>
        <body name="fixed_mount0_torso" pos="0 0 0">
          <inertial pos="0.0 0.0 0.0" quat="1.0 0.0 0.0 0.0" mass="0.0001" diaginertia="1e-08 1e-08 1e-08" />
        </body>
        <body name="fixed_mount0_pedestal" pos="0 0 0">
          <inertial pos="0.0 0.0 0.0" quat="0.6592669623548686 -0.2595049851818765 -0.2609449850996503 0.6556919625590065" mass="60.864" diaginertia="6.0869 5.81635 4.20915" />
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
  </equality>
  <sensor>
    <force name="gripper0_right_force_ee" site="gripper0_right_ft_frame" />
    <torque name="gripper0_right_torque_ee" site="gripper0_right_ft_frame" />
    <touch name="gripper0_right_touch1" site="gripper0_right_wiping_corner1_site" />
    <touch name="gripper0_right_touch2" site="gripper0_right_wiping_corner2_site" />
    <touch name="gripper0_right_touch3" site="gripper0_right_wiping_corner3_site" />
    <touch name="gripper0_right_touch4" site="gripper0_right_wiping_corner4_site" />
  </sensor>
  <tendon />
  <contact />
  <keyframe>
    <key name="init" qpos="0.0 0.65 0.0 -1.89 0.0 0.6 0.0" />
  </keyframe>
</mujoco>
