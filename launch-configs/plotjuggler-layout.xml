<?xml version='1.0' encoding='UTF-8'?>
<!-- hodyn: PlotJuggler layout for hodyn's topics (live: ROS2 Topic Subscriber; or an MCAP file).
     Curves plot the first three joints (array index [0]..[2]); see README "Plots". -->
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab tab_name="q, q', q''" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/joint_higher_derivatives/position[0]" color="#1f77b4"/>
       <curve name="/joint_higher_derivatives/position[1]" color="#ff7f0e"/>
       <curve name="/joint_higher_derivatives/position[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/joint_higher_derivatives/velocity[0]" color="#1f77b4"/>
       <curve name="/joint_higher_derivatives/velocity[1]" color="#ff7f0e"/>
       <curve name="/joint_higher_derivatives/velocity[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/joint_higher_derivatives/acceleration[0]" color="#1f77b4"/>
       <curve name="/joint_higher_derivatives/acceleration[1]" color="#ff7f0e"/>
       <curve name="/joint_higher_derivatives/acceleration[2]" color="#2ca02c"/>
       <curve name="/joint_accelerations/acceleration[0]" color="#aec7e8"/>
       <curve name="/joint_accelerations/acceleration[1]" color="#ffbb78"/>
       <curve name="/joint_accelerations/acceleration[2]" color="#98df8a"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab tab_name="jerk, snap, crackle" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/joint_higher_derivatives/jerk[0]" color="#1f77b4"/>
       <curve name="/joint_higher_derivatives/jerk[1]" color="#ff7f0e"/>
       <curve name="/joint_higher_derivatives/jerk[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/joint_higher_derivatives/snap[0]" color="#1f77b4"/>
       <curve name="/joint_higher_derivatives/snap[1]" color="#ff7f0e"/>
       <curve name="/joint_higher_derivatives/snap[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/joint_higher_derivatives/crackle[0]" color="#1f77b4"/>
       <curve name="/joint_higher_derivatives/crackle[1]" color="#ff7f0e"/>
       <curve name="/joint_higher_derivatives/crackle[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab tab_name="energies" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.500000;0.500000" count="2">
     <DockSplitter orientation="|" sizes="0.500000;0.500000" count="2">
      <DockArea name="...">
       <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/acceleration_energies/kinetic" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="...">
       <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/acceleration_energies/first_order" color="#1f77b4"/>
       </plot>
      </DockArea>
     </DockSplitter>
     <DockSplitter orientation="|" sizes="0.500000;0.500000" count="2">
      <DockArea name="...">
       <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/acceleration_energies/second_order" color="#1f77b4"/>
       </plot>
      </DockArea>
      <DockArea name="...">
       <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
        <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
        <limitY/>
        <curve name="/acceleration_energies/third_order" color="#1f77b4"/>
       </plot>
      </DockArea>
     </DockSplitter>
    </DockSplitter>
   </Container>
  </Tab>
  <Tab tab_name="Q, Q', Q''" containers="1">
   <Container>
    <DockSplitter orientation="-" sizes="0.333333;0.333333;0.333333" count="3">
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/higher_order_torques/effort[0]" color="#1f77b4"/>
       <curve name="/higher_order_torques/effort[1]" color="#ff7f0e"/>
       <curve name="/higher_order_torques/effort[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/higher_order_torques/effort_first_derivative[0]" color="#1f77b4"/>
       <curve name="/higher_order_torques/effort_first_derivative[1]" color="#ff7f0e"/>
       <curve name="/higher_order_torques/effort_first_derivative[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
     <DockArea name="...">
      <plot mode="TimeSeries" flip_x="false" flip_y="false" style="Lines">
       <range left="0.000000" right="1.000000" top="1.000000" bottom="0.000000"/>
       <limitY/>
       <curve name="/higher_order_torques/effort_second_derivative[0]" color="#1f77b4"/>
       <curve name="/higher_order_torques/effort_second_derivative[1]" color="#ff7f0e"/>
       <curve name="/higher_order_torques/effort_second_derivative[2]" color="#2ca02c"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="DataLoad MCAP"/>
  <plugin ID="ROS2 Topic Subscriber">
   <use_header_stamp value="true"/>
   <discard_large_arrays value="false"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
   <selected_topics value="/joint_accelerations;/joint_higher_derivatives;/acceleration_energies;/higher_order_torques;/estimated_joint_states;/segments;/diagnostics"/>
  </plugin>
 </Plugins>
 <previouslyLoaded_Streamer name="ROS2 Topic Subscriber"/>
 <customMathEquations/>
 <snippets/>
</root>
