//! The machine a run measured: core count, CPU model, kernel.

/// One line describing the machine.
pub fn describe() -> String {
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = cpu_model(&cpuinfo).unwrap_or("unknown CPU");
    let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease")
        .map_or_else(|_| "unknown".to_string(), |s| s.trim().to_string());
    format!("{cores} cores (nproc), {model}, Linux {kernel}")
}

/// The first `model name` of `/proc/cpuinfo`.
pub fn cpu_model(cpuinfo: &str) -> Option<&str> {
    cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, v)| v.trim())
}

#[cfg(test)]
mod tests {
    #[test]
    fn model_name_is_found() {
        let text = "processor\t: 0\nmodel name\t: Some CPU @ 2GHz\nflags\t: x\n";
        assert_eq!(super::cpu_model(text), Some("Some CPU @ 2GHz"));
        assert_eq!(super::cpu_model("nothing"), None);
    }
}
