<?xml version='1.0' encoding='UTF-8'?>
<!-- PlotJuggler layout for vibration_node's live view (default name and namespace /wc_vibration):
     ros2 run plotjuggler plotjuggler -l $(ros2 pkg prefix wc_vibration)/share/wc_vibration/config/plotjuggler_live.xml
     Seat and frame acceleration; the seat's a_w and VDV so far; the hours to the Directive's action values at
     this level; the estimated seat transmissibility peak. Series are PlotJuggler's ROS 2 names, topic/field.
     test_node_clock checks every topic and field below against what a running node publishes. -->
<root>
 <tabbed_widget name="Main Window" parent="main_window">
  <Tab containers="1" tab_name="wc_vibration live">
   <Container>
    <DockSplitter orientation="-" count="4" sizes="0.25;0.25;0.25;0.25">
     <DockArea name="seat and frame acceleration [m/s^2]">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="10" top="2" bottom="-2"/>
       <limitY/>
       <curve name="/wc_vibration/accel/seat/accel/linear/z" color="#1f77b4"/>
       <curve name="/wc_vibration/accel/frame/accel/linear/z" color="#d62728"/>
      </plot>
     </DockArea>
     <DockArea name="seat a_w [m/s^2] and VDV [m/s^1.75] so far">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="10" top="5" bottom="0"/>
       <limitY/>
       <curve name="/wc_vibration/exposure/seat/a_w/data" color="#2ca02c"/>
       <curve name="/wc_vibration/exposure/seat/running_a_w_1s/data" color="#98df8a"/>
       <curve name="/wc_vibration/exposure/seat/vdv/data" color="#9467bd"/>
      </plot>
     </DockArea>
     <DockArea name="hours to the action values at this level">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="10" top="10" bottom="0"/>
       <limitY/>
       <curve name="/wc_vibration/exposure/seat/time_to_eav_h/data" color="#ff7f0e"/>
       <curve name="/wc_vibration/exposure/seat/time_to_vdv_eav_h/data" color="#8c564b"/>
      </plot>
     </DockArea>
     <DockArea name="estimated T_seat peak: f_res [Hz] and T_peak">
      <plot mode="TimeSeries" style="Lines" flip_x="false" flip_y="false">
       <range left="0" right="10" top="5" bottom="0"/>
       <limitY/>
       <curve name="/wc_vibration/transmissibility/estimate/f_res_hz/data" color="#e377c2"/>
       <curve name="/wc_vibration/transmissibility/estimate/t_peak/data" color="#17becf"/>
      </plot>
     </DockArea>
    </DockSplitter>
   </Container>
  </Tab>
  <currentTabIndex index="0"/>
 </tabbed_widget>
 <use_relative_time_offset enabled="1"/>
 <Plugins>
  <plugin ID="ROS2 Topic Subscriber">
   <use_header_stamp value="false"/>
   <discard_large_arrays value="true"/>
   <max_array_size value="100"/>
   <boolean_strings_to_number value="true"/>
   <remove_suffix_from_strings value="true"/>
   <selected_topics value="/wc_vibration/accel/seat;/wc_vibration/accel/frame;/wc_vibration/exposure/seat/a_w;/wc_vibration/exposure/seat/running_a_w_1s;/wc_vibration/exposure/seat/vdv;/wc_vibration/exposure/seat/time_to_eav_h;/wc_vibration/exposure/seat/time_to_vdv_eav_h;/wc_vibration/transmissibility/estimate/f_res_hz;/wc_vibration/transmissibility/estimate/t_peak"/>
  </plugin>
 </Plugins>
 <previouslyLoaded_Datafiles/>
 <previouslyLoaded_Streamer name="ROS2 Topic Subscriber"/>
</root>
