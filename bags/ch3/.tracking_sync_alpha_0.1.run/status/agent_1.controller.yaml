detail: ''
exit_code: 0
node: /agent_1/controller
state: DONE
