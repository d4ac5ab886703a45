// Decodes an LCM log of a peic run with the Java types of peic_lcm_types.jar, one line per
// event: log_us,channel,type,utime,sequence,mode_or_status,sender_us,values (values at full
// precision, Double.toString). test/java/test_java_types.py compares it with peic_lcm_log.
// With --spy-types: the class lcm-spy's type database (lcm.spy.LCMTypeDatabase, what lcm-spy
// and lcm-logplayer-gui decode with) finds for each event's fingerprint.
import java.io.IOException;
import lcm.logging.Log;
import peic.lcmt_controller_status;
import peic.lcmt_robot_command;
import peic.lcmt_robot_state;

public class DecodeLog {
  static String join(double[] v) {
    StringBuilder b = new StringBuilder();
    for (int i = 0; i < v.length; ++i) b.append(i > 0 ? " " : "").append(Double.toString(v[i]));
    return b.toString();
  }

  /** The next event, or null at the end of the log. */
  static Log.Event next(Log log) throws IOException {
    try {
      return log.readNext();
    } catch (java.io.EOFException e) {
      return null;
    }
  }

  public static void main(String[] args) throws IOException {
    if (args[0].equals("--spy-types")) {
      lcm.spy.LCMTypeDatabase db = new lcm.spy.LCMTypeDatabase();
      Log log = new Log(args[1], "r");
      for (Log.Event ev = next(log); ev != null; ev = next(log)) {
        if (ev.data.length < 8) continue;
        long fp = java.nio.ByteBuffer.wrap(ev.data, 0, 8).getLong();
        Class<?> c = db.getClassByFingerprint(fp);
        System.out.println(ev.channel + "," + (c == null ? "none" : c.getName()));
      }
      return;
    }
    Log log = new Log(args[0], "r");
    for (Log.Event ev = next(log); ev != null; ev = next(log)) {
      String head = ev.utime + "," + ev.channel + ",";
      try {
        lcmt_robot_state s = new lcmt_robot_state(ev.data);
        System.out.println(head + "state," + s.utime + "," + s.sequence + "," + s.status + ",," + join(s.position));
        continue;
      } catch (IOException e) {
      }
      try {
        lcmt_robot_command c = new lcmt_robot_command(ev.data);
        System.out.println(head + "command," + c.utime + "," + c.sequence + "," + c.mode + "," + c.controller_utime + ","
                           + join(c.input));
        continue;
      } catch (IOException e) {
      }
      try {
        lcmt_controller_status t = new lcmt_controller_status(ev.data);
        System.out.println(head + "status," + t.utime + "," + t.sequence + "," + t.safety_flags + ",," + t.step_us);
        continue;
      } catch (IOException e) {
      }
      System.out.println(head + "unknown,,,,,");
    }
  }
}
